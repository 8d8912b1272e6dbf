//! The solver's model: a validated network and a parameter set flattened into CGS arrays over all grid nodes
//! (struct of arrays), with per-junction, per-terminal and heart constants. Built once per run; read-only while
//! the solver steps.
//!
//! Junction constants (2.3.4)–(2.3.11): k = (1 − 1/Kc)², f = 1/Kc², and Pedley's λ_n = (16C/√2)·[(1/Re₁)(D₁/Dₙ)
//! (Lₙ/Dₙ)]^½ (2.3.6), held constant in time as the thesis does (Section 2.3.1.c), with Re₁ the parent's Reynolds
//! number at its reference (Murray) mean flow and Lₙ the daughter's simulated length. A stenosis junction carries
//! Young and Tsai's law ([`super::stenosis`]) with A0 the parent's distal reference area.

use super::inlet::{Inlet, PeriodicWaveform};
use super::memory::MemoryKind;
use super::parameters::Parameters;
use super::tube_law::TubeLaw;
use crate::kernels::creep::CreepParameters;
use crate::network::Network;
use crate::units::{bpm_to_period_s, ml_per_mmhg_to_cgs, mmhg_per_ml_to_cgs, mmhg_to_dyn_cm2, pru_to_cgs};

/// Wall friction model.
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub enum Friction {
    /// Steady Poiseuille friction, F = 8πμu/(ρA) (the first term of (2.2.25)).
    Poiseuille,
    /// Poiseuille plus Zielke's frequency-dependent term (2.2.21)–(2.2.25).
    Zielke,
    /// Steady friction of an assumed velocity profile u(r) ∝ 1 − (r/R)^γ (openBF, Boileau et al. 2015 eq. 2):
    /// F = 2(γ+2)πμu/(ρA); γ = 2 is Poiseuille's.
    Profile { gamma: f64 },
}

impl Friction {
    /// k in the steady term kπμu/(ρA).
    pub fn steady_factor(&self) -> f64 {
        match self {
            Friction::Poiseuille | Friction::Zielke => crate::kernels::zielke::POISEUILLE_STEADY_FACTOR,
            Friction::Profile { gamma } => crate::kernels::zielke::profile_steady_factor(*gamma),
        }
    }
}

/// Wall law.
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub enum Wall {
    /// The elastic tube law (2.2.10).
    Elastic,
    /// Holenstein's viscoelastic law (2.2.27)–(2.2.33) with Fung's creep (2.2.28), normalized as the thesis's
    /// (2.2.33)–(2.2.34) intend: the instantaneous elastic law keeps the segment's c0 in its exponent and
    /// Aᵉ0 = A0/(1 + J∞), J∞ = a ln(τ2/τ1) = 1.868 (the thesis prints the factor as 1.8681 instead of 2.868). The
    /// static (fully crept) law then passes through A0 at P0 with compliance A0/(ρc0²), the elastic model's; the
    /// instantaneous wave speed is c0·√(1 + J∞) (DESIGN §10, DESIGN-NOTES.md).
    Viscoelastic(CreepParameters),
    /// A Kelvin–Voigt wall, P = Pe(A) + (Γ/(A0√A))·∂A/∂t with Γ = b1/(2r0) + b0 (openBF's `visco-elastic`; CGS:
    /// b0 in dyn·s/cm, b1 in dyn·s). Linearized, its term in the momentum equation is ν ∂²Q/∂x² with
    /// ν = Γ/(ρ√A0), taken by a Crank–Nicolson step on Q after each hyperbolic step (`super::kelvin_voigt`).
    KelvinVoigt { b0: f64, b1: f64 },
}

/// Which modulus of the viscoelastic wall a segment's c0 (Table 3.1's Young's modulus, through (3.1.1)) stands
/// for (DESIGN §10, DESIGN-NOTES "The viscoelastic normalization"). The two readings of (2.2.33)–(2.2.34) differ
/// by the factor 1 + J∞ = 2.868 in the wall's stiffness at every frequency.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum CreepReference {
    /// c0 is the static (fully crept) wall's: the static law is the elastic model's, A0 at P0 with compliance
    /// A0/(ρc0²); the wall is stiffer at pulse frequencies (1.19× at 2 Hz, 1.48× at 10 Hz) and c0·√(1 + J∞) at
    /// the instantaneous limit. The default: Table 3.1's moduli are static measurements.
    #[default]
    Static,
    /// c0 is the instantaneous wall's: the static compliance is (1 + J∞) times the elastic model's. The thesis's
    /// own reading, as its total arterial compliance of 0.002 cm⁵/dyn (Section 3.1.5: 2.67 ml/mmHg, against
    /// 2.868 × 0.95 = 2.72 ml/mmHg for the tree) shows; `--preset thesis`.
    Instantaneous,
}

/// Numerical and run-control options, apart from the physics.
#[derive(Debug, Clone, PartialEq)]
pub struct SolverOptions {
    /// Fraction of the Courant limit (2.2.13) used for the time step.
    pub cfl: f64,
    /// The lumped loop is advanced every this many arterial steps, with the arterial exchange flows averaged over
    /// the interval (Section 2.4).
    pub loop_interval_steps: usize,
    /// Largest RK4 sub-step of the lumped loop (s); the right heart's valves make it stiff.
    pub loop_max_substep_s: f64,
    pub friction: Friction,
    pub wall: Wall,
    /// Which modulus of a viscoelastic wall c0 stands for (no effect on the other walls).
    pub creep_reference: CreepReference,
    /// How the memory terms of friction and wall are computed.
    pub memory: MemoryKind,
    /// Beats at least, and at most, before the steady state is accepted or the run gives up.
    pub min_beats: usize,
    pub max_beats: usize,
    /// Steady state: the RMS change of the aortic root pressure between consecutive beats, as a fraction of the
    /// beat's pulse pressure, falls below this.
    pub steady_tolerance: f64,
    /// Interval at which waveforms are sampled (s).
    pub sample_interval_s: f64,
    /// Uniform arterial pressure the run starts from (mmHg).
    pub initial_pressure_mmhg: f64,
    /// The whole closed circulation, or Section 4.3's reduced model: the ventricle filled to EDV at each beat's
    /// start, the arteries draining to the constant venous pressure `pv` (the CVP), no loop.
    pub circulation: crate::lumped::lumped_model::Circulation,
    /// The baroreflex (Section 2.5), off by default: its parameters and the probe whose beat-mean pressure it
    /// senses (the carotid sinus).
    pub baroreflex: Option<(crate::lumped::baroreflex::BaroreflexParams, super::recorder::Probe)>,
    /// Multirate stepping (`solver::multirate`): segments whose Courant limit is far below the rest of the tree's
    /// take substeps instead of setting the global step. On by default; off reproduces single-rate stepping.
    pub multirate: bool,
    /// A closed circulation's start distributed as its 0-D periodic state ([`super::WarmStart`]); the
    /// blood volume stays the one `initial_pressure_mmhg` defines. None: the uniform start.
    pub warm_start: Option<super::state::WarmStart>,
    /// Threads one run's steps use: 1, or 2 (the tree's segments and junctions in two halves of about equal
    /// nodes, on a pool of its own). For large networks (ADAN56's 8,936 nodes); on small ones the threads'
    /// handshakes cost more than they save.
    pub threads: usize,
}

impl SolverOptions {
    /// Apply a network's `[physics]` table (friction and wall law), if it has one. It takes a validated
    /// [`Network`], whose physics table is complete.
    pub fn apply_description(&mut self, network: &Network) {
        use crate::network::{FrictionChoice, WallChoice};
        let d = network.description();
        if let Some(ph) = &d.physics {
            self.friction = match ph.friction {
                FrictionChoice::Poiseuille => Friction::Poiseuille,
                FrictionChoice::Zielke => Friction::Zielke,
                FrictionChoice::Profile => Friction::Profile { gamma: ph.profile_gamma.expect("validated") },
            };
            self.wall = match ph.wall {
                WallChoice::Elastic => Wall::Elastic,
                WallChoice::Viscoelastic => Wall::Viscoelastic(CreepParameters::thesis()),
                WallChoice::KelvinVoigt => Wall::KelvinVoigt {
                    b0: ph.kelvin_voigt_b0_dyn_s_cm.expect("validated"),
                    b1: ph.kelvin_voigt_b1_dyn_s.expect("validated"),
                },
            };
        }
    }
}

impl Default for SolverOptions {
    fn default() -> Self {
        SolverOptions {
            cfl: 0.9,
            loop_interval_steps: 10,
            loop_max_substep_s: 5e-4,
            friction: Friction::Zielke,
            wall: Wall::Viscoelastic(CreepParameters::thesis()),
            creep_reference: CreepReference::Static,
            memory: MemoryKind::Recursive,
            min_beats: 3,
            max_beats: 40,
            steady_tolerance: 0.005,
            sample_interval_s: 1e-3,
            initial_pressure_mmhg: 90.0,
            circulation: crate::lumped::lumped_model::Circulation::Closed,
            baroreflex: None,
            multirate: true,
            warm_start: None,
            threads: 1,
        }
    }
}

/// One segment's place in the flat node arrays.
#[derive(Debug, Clone)]
pub struct SegmentModel {
    /// The user's id and name, for messages.
    pub id: u32,
    pub name: String,
    /// First node in the flat arrays.
    pub offset: usize,
    pub nodes: usize,
    pub dx: f64,
    /// Anatomical copies it stands for.
    pub multiplicity: f64,
}

#[derive(Debug, Clone)]
pub struct BranchModel {
    /// Segment index.
    pub segment: usize,
    /// Its end node in the flat arrays (the parent's distal node, a daughter's proximal node).
    pub node: usize,
    /// Entry/exit length x in the control volume (cm).
    pub x: f64,
    /// How many times its flux counts in this junction (2 for a mirrored daughter).
    pub count: f64,
    /// Kinetic-energy factors f and k (2.3.10)–(2.3.11), and Pedley's λ (2.3.6); 0 for the parent.
    pub f: f64,
    pub k: f64,
    pub lambda: f64,
}

#[derive(Debug, Clone)]
pub struct JunctionModel {
    /// The user's id.
    pub id: u32,
    /// Branch 0 is the parent, the others the daughters.
    pub branches: Vec<BranchModel>,
    /// A stenosis junction's Young–Tsai law (one daughter), on the flow leaving the parent.
    pub stenosis: Option<super::stenosis::StenosisModel>,
}

#[derive(Debug, Clone)]
pub struct TerminalModel {
    pub segment: usize,
    pub node: usize,
    pub z0: f64,
    pub rs: f64,
    pub cs: f64,
    pub multiplicity: f64,
}

/// A time-varying-elastance ventricle (2.3.14), (2.3.21), CGS.
#[derive(Debug, Clone, Copy)]
pub struct VentricleModel {
    pub e_max: f64,
    pub e_min: f64,
    pub v0: f64,
    /// σ (s/cm³).
    pub sigma: f64,
}

#[derive(Debug, Clone)]
pub struct HeartModel {
    pub period: f64,
    /// Start of the current beat (s): beats are `period` long from here. It moves only when the baroreflex changes
    /// the period between beats.
    pub beat_start: f64,
    /// Ω, fraction of the period taken by the half-sine E*(t).
    pub omega: f64,
    pub pth: f64,
    pub left: VentricleModel,
    pub right: VentricleModel,
    pub c_sinus: f64,
    /// Inertance length a of the valve (2.3.15), cm.
    pub inertance_length: f64,
    pub closing_volume: f64,
    /// The root segment and its proximal node.
    pub segment: usize,
    pub node: usize,
}

impl HeartModel {
    /// Normalized activation e(t) in [0, 1]: a half sine over the first Ω of each period (Section 2.3.2.b).
    #[inline]
    pub fn activation(&self, t: f64) -> f64 {
        let tc = (t - self.beat_start).rem_euclid(self.period);
        let ts = self.omega * self.period;
        if tc < ts {
            (std::f64::consts::PI * tc / ts).sin()
        } else {
            0.0
        }
    }

    #[inline]
    pub fn elastance(v: &VentricleModel, activation: f64) -> f64 {
        v.e_min + (v.e_max - v.e_min) * activation
    }
}

/// The lumped venous and pulmonary loop, Table 3.5, CGS.
#[derive(Debug, Clone, Copy)]
pub struct LoopModel {
    pub c_v: f64,
    pub r_v: f64,
    pub r_ro: f64,
    pub c_pa: f64,
    pub r_pa: f64,
    pub c_pv: f64,
    pub r_pv: f64,
    /// Change of the venous zero-pressure volume from its nominal value (cm³; baroreflex (2.5.5)); 0 nominally.
    pub venous_unstressed_change: f64,
}

/// Everything the solver reads while it steps.
#[derive(Debug, Clone)]
pub struct Model {
    pub rho: f64,
    pub mu: f64,
    /// Reference pressure P0 and initial venous pressure (dyn/cm²).
    pub p_ref: f64,
    pub pv_initial: f64,
    pub segments: Vec<SegmentModel>,
    /// Per node: tube law, leakage coefficient Φ (cm⁴/(dyn·s)), and the segment it belongs to.
    pub law: Vec<TubeLaw>,
    /// The same laws as arrays, for the per-node loops.
    pub law_arrays: super::tube_law::LawArrays,
    pub phi: Vec<f64>,
    pub node_segment: Vec<usize>,
    /// Per node: the mean flow at the reference state (cm³/s), used for the initial state.
    pub q_ref: Vec<f64>,
    /// Per node: the reference radius R0 (cm), the length scale of the friction memory.
    pub radius0: Vec<f64>,
    /// Per node: the Kelvin–Voigt wall's ν = Γ/(ρ√A0) (cm²/s); empty for the other walls.
    pub wall_viscosity: Vec<f64>,
    pub junctions: Vec<JunctionModel>,
    pub terminals: Vec<TerminalModel>,
    pub heart: HeartModel,
    pub inlet: Inlet,
    /// The lumped loop; none with a prescribed inflow and no `[loop]`: the venous pressure stays `pv_initial`.
    pub lumped: Option<LoopModel>,
    /// k of the steady friction term kπμu/(ρA), from `options.friction`.
    pub friction_steady_factor: f64,
    pub options: SolverOptions,
    /// The peripheral resistance the terminals and leakage stand for at this run's svr_scale (PRU).
    pub peripheral_resistance_pru: f64,
}

impl Model {
    pub fn new(network: &Network, params: &Parameters, mut options: SolverOptions) -> Model {
        let d = network.description();
        let rho = d.blood.density_g_cm3;
        let mu = params.viscosity_poise();
        // Table 4.1's parameter 12, where set, is the wall's creep amplitude (τ1, τ2 stay the options').
        if let (Wall::Viscoelastic(c), Some(a)) = (options.wall, params.creep_amplitude()) {
            options.wall = Wall::Viscoelastic(CreepParameters { a, ..c });
        }
        let p_ref = mmhg_to_dyn_cm2(d.reference.pressure_mmhg);
        let b = d.wall.as_ref().map_or(0.0, |w| w.wave_speed_pressure_slope_per_mmhg) / crate::units::DYN_CM2_PER_MMHG;
        let stiffness = params.stiffness_scale.sqrt();

        let mut segments = Vec::with_capacity(network.segments().len());
        let mut law = Vec::new();
        let mut phi = Vec::new();
        let mut node_segment = Vec::new();
        let mut q_ref = Vec::new();
        let mut radius0 = Vec::new();
        let mut wall_viscosity = Vec::new();
        // Viscoelastic normalization: the instantaneous elastic law carries A0/(1 + J∞) and c0 (2.2.33)–(2.2.34).
        let creep_total = match options.wall {
            Wall::Viscoelastic(c) => c.total_creep(),
            Wall::Elastic | Wall::KelvinVoigt { .. } => 0.0,
        };
        // With c0 the instantaneous wall's, the static law below is built on c0/√(1 + J∞).
        let reference_scale = match options.creep_reference {
            CreepReference::Static => 1.0,
            CreepReference::Instantaneous => 1.0 / (1.0 + creep_total).sqrt(),
        };
        for (s, g) in network.geometry().iter().enumerate() {
            segments.push(SegmentModel {
                id: network.segments()[s].id,
                name: network.segments()[s].name.clone(),
                offset: law.len(),
                nodes: g.nodes(),
                dx: g.dx_cm * params.length_scale,
                multiplicity: network.multiplicity(s),
            });
            for j in 0..g.nodes() {
                // The Laplace law scales the same way: (√(A0/(1+J)) + x/(β√(1+J)))² = (√A0 + x/β)²/(1+J), and β ∝ c0²
                // at fixed √A0 gives β√(1+J) from c0·(1+J)^¼ at A0/(1+J). The static law is then the given law.
                let (a0, c0) = (g.area0_cm2[j] / (1.0 + creep_total), g.c0_cm_s[j] * stiffness * reference_scale);
                law.push(match g.tube_law {
                    crate::network::TubeLawChoice::Exponential => TubeLaw::elastic(a0, c0, p_ref, b, rho),
                    crate::network::TubeLawChoice::Laplace => {
                        TubeLaw::laplace(a0, c0 * (1.0 + creep_total).powf(0.25), p_ref, rho)
                    }
                });
                radius0.push(g.radius_cm[j]);
                if let Wall::KelvinVoigt { b0, b1 } = options.wall {
                    let gamma = b1 / (2.0 * g.radius_cm[j]) + b0;
                    wall_viscosity.push(gamma / (rho * g.area0_cm2[j].sqrt()));
                }
                phi.push(g.leakage_coefficient[j] / (params.svr_scale * params.length_scale));
                node_segment.push(s);
                q_ref.push(g.murray_flow_ml_s[j]);
            }
        }

        let nu = mu / rho;
        let mut junctions = Vec::with_capacity(network.junctions().len());
        for (j, junction) in network.junctions().iter().enumerate() {
            let (p, ds) = network.junction_segments(j);
            let sp = &segments[p];
            let parent_node = sp.offset + sp.nodes - 1;
            let gp = &network.geometry()[p];
            let a1 = gp.area0_cm2[gp.nodes() - 1];
            let d1 = 2.0 * (a1 / std::f64::consts::PI).sqrt();
            let re1 = (gp.murray_flow_ml_s[gp.nodes() - 1] / a1) * d1 / nu;
            let mut branches = vec![BranchModel {
                segment: p,
                node: parent_node,
                x: junction.parent_entry_length_cm * params.length_scale,
                count: 1.0,
                f: 1.0,
                k: 0.0,
                lambda: 0.0,
            }];
            for (&di, daughter) in ds.iter().zip(&junction.daughters) {
                let gd = &network.geometry()[di];
                let dn = 2.0 * (gd.area0_cm2[0] / std::f64::consts::PI).sqrt();
                let ln = gd.length_cm * params.length_scale;
                let lambda = if re1 > 0.0 && daughter.pedley_c > 0.0 {
                    16.0 * daughter.pedley_c / std::f64::consts::SQRT_2 * ((d1 / dn) * (ln / dn) / re1).sqrt()
                } else {
                    0.0
                };
                let kc = params.contraction_coefficient(daughter.contraction);
                branches.push(BranchModel {
                    segment: di,
                    node: segments[di].offset,
                    x: daughter.entry_length_cm * params.length_scale,
                    count: if network.segments()[di].mirrored { 2.0 } else { 1.0 },
                    f: 1.0 / (kc * kc),
                    k: (1.0 - 1.0 / kc).powi(2),
                    lambda,
                });
            }
            // A0 of the law: the parent's distal reference area (the unobstructed lumen just proximal of it).
            let stenosis = junction.stenosis.as_ref().map(|st| {
                super::stenosis::StenosisModel::young_tsai(
                    a1,
                    st.area_reduction_percent / 100.0,
                    st.length_cm * params.length_scale,
                    rho,
                    mu,
                )
            });
            junctions.push(JunctionModel { id: junction.id, branches, stenosis });
        }

        let terminals = network
            .terminals()
            .iter()
            .map(|t| {
                let sm = &segments[t.segment];
                let z0 = t.z0_cgs * stiffness;
                let mut rs = t.resistance_cgs * params.svr_scale;
                if t.splanchnic {
                    // The bed's flow at the reference pressure scales: (Z0 + Rs) divided by the factor.
                    rs = (z0 + rs) / params.effective_splanchnic_scale() - z0;
                }
                TerminalModel {
                    segment: t.segment,
                    node: sm.offset + sm.nodes - 1,
                    z0,
                    rs,
                    cs: t.compliance_cgs * params.terminal_compliance_factor() / params.stiffness_scale,
                    multiplicity: sm.multiplicity,
                }
            })
            .collect();

        // With a prescribed inflow and no [heart], the heart model only carries the period and the root; its
        // ventricles (the standard case's nominal ones, in `params`) are never stepped.
        let (valve_inertance_radii, closing_volume) = match &d.heart {
            Some(h) => (h.valve_inertance_length_radii, h.valve_closing_volume_ml),
            None => (3.0, 0.0),
        };
        let root = network.root();
        let root_radius = (network.geometry()[root].area0_cm2[0] / std::f64::consts::PI).sqrt();
        let heart = HeartModel {
            period: bpm_to_period_s(params.hr_bpm),
            beat_start: 0.0,
            omega: params.systolic_fraction(),
            pth: mmhg_to_dyn_cm2(params.pth_mmhg),
            left: VentricleModel {
                e_max: mmhg_per_ml_to_cgs(params.elv_max_mmhg_ml),
                e_min: mmhg_per_ml_to_cgs(params.elv_min_mmhg_ml),
                v0: params.lv_v0_ml,
                sigma: params.sigma_s_ml,
            },
            right: VentricleModel {
                e_max: mmhg_per_ml_to_cgs(params.rv_emax_mmhg_ml),
                e_min: mmhg_per_ml_to_cgs(params.rv_emin_mmhg_ml),
                v0: params.rv_v0_ml,
                sigma: 0.0,
            },
            c_sinus: if d.heart.is_some() { ml_per_mmhg_to_cgs(params.c_sinus_ml_mmhg) } else { 0.0 },
            inertance_length: valve_inertance_radii * root_radius,
            closing_volume,
            segment: root,
            node: segments[root].offset,
        };
        // The loop's values are the parameters' (Table 4.1, 14–20), which start from the description's `[loop]`.
        let lumped = d.lumped_loop.as_ref().map(|_| LoopModel {
            c_v: ml_per_mmhg_to_cgs(params.c_v_ml_mmhg),
            r_v: pru_to_cgs(params.r_v_pru),
            r_ro: pru_to_cgs(params.r_ro_pru),
            c_pa: ml_per_mmhg_to_cgs(params.c_pa_ml_mmhg),
            r_pa: pru_to_cgs(params.r_pa_pru),
            c_pv: ml_per_mmhg_to_cgs(params.c_pv_ml_mmhg),
            r_pv: pru_to_cgs(params.r_pv_pru),
            venous_unstressed_change: 0.0,
        });
        let friction_steady_factor = options.friction.steady_factor();
        let model = Model {
            rho,
            mu,
            p_ref,
            pv_initial: mmhg_to_dyn_cm2(params.pv_mmhg),
            segments,
            law_arrays: super::tube_law::LawArrays::new(&law),
            law,
            phi,
            node_segment,
            q_ref,
            radius0,
            wall_viscosity,
            junctions,
            terminals,
            heart,
            inlet: Inlet::Ventricle,
            lumped,
            friction_steady_factor,
            options,
            peripheral_resistance_pru: crate::units::cgs_to_pru(params.peripheral_resistance_cgs(network)),
        };
        match &d.inlet {
            Some(i) => model.with_prescribed_inflow(
                PeriodicWaveform::new(i.period_s, i.time_s.clone(), i.flow_ml_s.clone())
                    .and_then(|w| w.with_interpolation(i.interpolation))
                    .expect("validated"),
            ),
            None => model,
        }
    }

    /// Drive the root with a prescribed inflow instead of the ventricle; the cardiac period becomes the waveform's.
    pub fn with_prescribed_inflow(mut self, inflow: PeriodicWaveform) -> Model {
        self.heart.period = inflow.period;
        self.inlet = Inlet::Flow(inflow);
        self
    }

    pub fn node_count(&self) -> usize {
        self.law.len()
    }
}
