//! The tube laws: area from pressure and its inverse, and the wave speed.
//!
//! **Exponential (the thesis's, default).** With Stettler's pressure-dependent wave speed c(P) = c0·(1 + b·x),
//! x = P − P0 (2.2.9, with g(z) chosen so that c(P0) = c0(z), DESIGN §4), integrating c² = A/(ρ ∂A/∂P) (2.2.8)
//! gives exactly (2.2.10):
//!
//! A(P) = A0·exp(x / (ρ c0 c(P))),
//!
//! whose inverse is closed-form: with s = ρc0²·ln(A/A0), x = s / (1 − b·s). For b = 0 this is the plain exponential
//! law A = A0·exp(x/(ρc0²)), whose wave speed is c0 at every pressure.
//!
//! **Laplace (openBF's, the Boileau et al. 2015 benchmarks').** A thin linearly elastic wall in the Laplace
//! relation: P = P0 + β(√A − √A0) with β = (4/3)√π·E·h0/A0 (openBF's `src/vessel.jl` writes the same law as
//! P = Pext + β'(√(A/A0) − 1), β' = β√A0; Boileau et al. 2015, eq. 3 with ν = ½), so A(P) = (√A0 + x/β)² and
//! c² = A/(ρ ∂A/∂P) = β√A/(2ρ): c0² = β√A0/(2ρ) at the reference. The law is stored through its c0:
//! β = 2ρc0²/√A0, so every consumer of the reference wave speed (grid, Courant limit, matched Z0) is shared.
//!
//! A viscoelastic wall (2.2.27) adds its creep to the instantaneous elastic area Aᵉ(P) above: over a step the area
//! is affine in the new Aᵉ, A = gain·Aᵉ(P) + history (see [`super::memory`]), which `gain` and `history` carry; an
//! elastic wall has gain 1 and history 0. The inverse stays closed-form for both laws: P = Aᵉ⁻¹((A − history)/gain),
//! and c² = ce²·A/(gain·Aᵉ), ce the elastic law's speed at Aᵉ.
//!
//! Everything is CGS: pressure in dyn/cm², area in cm², speed in cm/s, ρ in g/cm³.

/// Which elastic law a node follows.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum LawKind {
    /// A = A0·exp(x/(ρc0c(P))), (2.2.10).
    #[default]
    Exponential,
    /// P = P0 + β(√A − √A0), β = 2ρc0²/√A0 (openBF).
    Laplace,
}

/// Reference values of the tube law at one node.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TubeLaw {
    /// A0: area at the reference pressure.
    pub a0: f64,
    /// c0: wave speed at the reference pressure.
    pub c0: f64,
    /// P0: the reference pressure.
    pub p0: f64,
    /// b: relative wave-speed slope, 1/(dyn/cm²) (exponential law only; 0 for the Laplace law).
    pub b: f64,
    /// ρ, blood density.
    pub rho: f64,
    /// The wall's creep over the current step: A = gain·Aᵉ + history (1 and 0 for an elastic wall).
    pub gain: f64,
    pub history: f64,
    pub kind: LawKind,
    /// √A0 and β = 2ρc0²/√A0 (dyn/cm³), precomputed for the Laplace law.
    sqrt_a0: f64,
    beta: f64,
}

impl TubeLaw {
    /// An exponential law (gain 1, history 0).
    pub fn elastic(a0: f64, c0: f64, p0: f64, b: f64, rho: f64) -> Self {
        TubeLaw::with_kind(LawKind::Exponential, a0, c0, p0, b, rho)
    }

    /// The Laplace law P = P0 + β(√A − √A0), given by its reference wave speed c0 (β = 2ρc0²/√A0).
    pub fn laplace(a0: f64, c0: f64, p0: f64, rho: f64) -> Self {
        TubeLaw::with_kind(LawKind::Laplace, a0, c0, p0, 0.0, rho)
    }

    /// A law of the given kind (`b` is ignored by the Laplace law).
    pub fn with_kind(kind: LawKind, a0: f64, c0: f64, p0: f64, b: f64, rho: f64) -> Self {
        let sqrt_a0 = a0.sqrt();
        let b = if kind == LawKind::Laplace { 0.0 } else { b };
        TubeLaw { a0, c0, p0, b, rho, gain: 1.0, history: 0.0, kind, sqrt_a0, beta: 2.0 * rho * c0 * c0 / sqrt_a0 }
    }

    /// β of the Laplace law, 2ρc0²/√A0 (dyn/cm³); for the exponential law, the same expression (its β at P0).
    pub fn beta(&self) -> f64 {
        self.beta
    }

    /// The same law with the creep of a step.
    #[inline]
    pub fn with_creep(&self, gain: f64, history: f64) -> Self {
        TubeLaw { gain, history, ..*self }
    }

    /// The instantaneous elastic area Aᵉ(P) (2.2.33); for an elastic wall, the area.
    #[inline]
    pub fn elastic_area(&self, p: f64) -> f64 {
        let x = p - self.p0;
        match self.kind {
            LawKind::Exponential => self.a0 * (x / (self.rho * self.c0 * self.c0 * (1.0 + self.b * x))).exp(),
            LawKind::Laplace => {
                let r = self.sqrt_a0 + x / self.beta;
                r * r
            }
        }
    }

    /// Area at pressure `p`.
    #[inline]
    pub fn area(&self, p: f64) -> f64 {
        self.gain * self.elastic_area(p) + self.history
    }

    /// Pressure at area `a` (the inverse tube law). Returns NaN where the law has no inverse (b·s ≥ 1, or an
    /// elastic area ≤ 0), which the solver reports as divergence.
    #[inline]
    pub fn pressure(&self, a: f64) -> f64 {
        let ae = (a - self.history) / self.gain;
        match self.kind {
            LawKind::Exponential => {
                let s = self.rho * self.c0 * self.c0 * (ae / self.a0).ln();
                let d = 1.0 - self.b * s;
                if d > 0.0 {
                    self.p0 + s / d
                } else {
                    f64::NAN
                }
            }
            LawKind::Laplace => {
                if ae > 0.0 {
                    self.p0 + self.beta * (ae.sqrt() - self.sqrt_a0)
                } else {
                    f64::NAN
                }
            }
        }
    }

    /// Elastic wave speed ce(P) = √(Aᵉ/(ρ ∂Aᵉ/∂P)).
    #[inline]
    fn elastic_wave_speed(&self, p: f64) -> f64 {
        match self.kind {
            LawKind::Exponential => self.c0 * (1.0 + self.b * (p - self.p0)),
            // c² = β√A/(2ρ) with √A = √A0 + x/β.
            LawKind::Laplace => (self.beta * (self.sqrt_a0 + (p - self.p0) / self.beta) / (2.0 * self.rho)).sqrt(),
        }
    }

    /// Wave speed c = √(A/(ρ ∂A/∂P)): c(P) of (2.2.9) or √(β√A/(2ρ)) for an elastic wall; with creep, the
    /// instantaneous speed.
    #[inline]
    pub fn wave_speed(&self, p: f64) -> f64 {
        let ce = self.elastic_wave_speed(p);
        if self.history == 0.0 && self.gain == 1.0 {
            ce
        } else {
            let ge = self.gain * self.elastic_area(p);
            ce * ((ge + self.history) / ge).sqrt()
        }
    }

    /// The instantaneous wave speed of a node whose state is pressure `p` and area `a` = gain·Aᵉ(p) + `history`:
    /// the same value as [`TubeLaw::wave_speed`] of the law with that creep, c = ce·√(A/Aᵉ·gain) = ce·√(a/(a −
    /// history)), without evaluating Aᵉ(p) (no exponential): the per-step Courant and divergence scan calls it at
    /// every node. NaN or infinite where a ≤ history (no elastic area), which the scan reports.
    #[inline]
    pub fn wave_speed_of_state(&self, p: f64, a: f64, history: f64) -> f64 {
        let ce = self.elastic_wave_speed(p);
        if history == 0.0 {
            ce
        } else {
            ce * (a / (a - history)).sqrt()
        }
    }

    /// Area and compliance per unit length at pressure `p`, ([`TubeLaw::area`], [`TubeLaw::area_compliance`])
    /// from one evaluation of the elastic law: the boundary Newton iterations need both at every iterate.
    #[inline]
    pub fn area_and_compliance(&self, p: f64) -> (f64, f64) {
        match self.kind {
            LawKind::Exponential => {
                let ge = self.gain * self.elastic_area(p);
                let ce = self.elastic_wave_speed(p);
                (ge + self.history, ge / (self.rho * ce * ce))
            }
            LawKind::Laplace => (self.area(p), self.area_compliance(p)),
        }
    }

    /// Compliance per unit length ∂A/∂P.
    #[inline]
    pub fn area_compliance(&self, p: f64) -> f64 {
        match self.kind {
            LawKind::Exponential => {
                let ce = self.elastic_wave_speed(p);
                self.gain * self.elastic_area(p) / (self.rho * ce * ce)
            }
            LawKind::Laplace => self.gain * 2.0 * (self.sqrt_a0 + (p - self.p0) / self.beta) / self.beta,
        }
    }
}

/// The tube laws of every node as plain arrays (struct of arrays), for the loops that visit every node every step
/// (the interior scheme, the divergence and Courant scan): no 80-byte [`TubeLaw`] per node and, when the whole tree
/// follows one kind of law (every network sphygmo builds does), no match on the kind per node, so that those loops
/// vectorize. The same arithmetic as [`TubeLaw`]'s, so the results are identical.
#[derive(Debug, Clone, Default)]
pub struct LawArrays {
    /// Per node, its kind of law; and the one kind all follow, if they do.
    pub kinds: Vec<LawKind>,
    pub uniform: Option<LawKind>,
    pub p0: Vec<f64>,
    /// Exponential law: ρc0², A0 and b. Laplace law: β, √A0 and 0.
    pub scale: Vec<f64>,
    pub reference: Vec<f64>,
    pub b: Vec<f64>,
    /// The elastic wave speed as an affine function of P − P0: ce = speed0 + slope·(P − P0) (exponential law: c0
    /// and c0·b), or ce² = speed0 + slope·(P − P0) (Laplace law: β√A0/(2ρ) and 1/(2ρ)).
    pub speed0: Vec<f64>,
    pub slope: Vec<f64>,
}

impl LawArrays {
    pub fn new(laws: &[TubeLaw]) -> LawArrays {
        let kinds: Vec<LawKind> = laws.iter().map(|l| l.kind).collect();
        let first = kinds.first().copied().unwrap_or_default();
        let uniform = kinds.iter().all(|&k| k == first).then_some(first);
        let col = |exp: &dyn Fn(&TubeLaw) -> f64, lap: &dyn Fn(&TubeLaw) -> f64| {
            laws.iter()
                .map(|l| match l.kind {
                    LawKind::Exponential => exp(l),
                    LawKind::Laplace => lap(l),
                })
                .collect::<Vec<f64>>()
        };
        LawArrays {
            uniform,
            p0: laws.iter().map(|l| l.p0).collect(),
            scale: col(&|l| l.rho * l.c0 * l.c0, &|l| l.beta),
            reference: col(&|l| l.a0, &|l| l.sqrt_a0),
            b: col(&|l| l.b, &|_| 0.0),
            speed0: col(&|l| l.c0, &|l| l.beta * l.sqrt_a0 / (2.0 * l.rho)),
            slope: col(&|l| l.c0 * l.b, &|l| 1.0 / (2.0 * l.rho)),
            kinds,
        }
    }
}

impl LawArrays {
    /// The laws of nodes `r` (one segment's), indexed from 0.
    pub fn slice(&self, r: std::ops::Range<usize>) -> LawSlice<'_> {
        LawSlice {
            kinds: &self.kinds[r.clone()],
            p0: &self.p0[r.clone()],
            scale: &self.scale[r.clone()],
            reference: &self.reference[r.clone()],
            b: &self.b[r.clone()],
            speed0: &self.speed0[r.clone()],
            slope: &self.slope[r],
        }
    }
}

/// Some nodes' laws (see [`LawArrays`]), indexed from 0.
#[derive(Debug, Clone, Copy)]
pub struct LawSlice<'a> {
    pub kinds: &'a [LawKind],
    pub p0: &'a [f64],
    pub scale: &'a [f64],
    pub reference: &'a [f64],
    pub b: &'a [f64],
    pub speed0: &'a [f64],
    pub slope: &'a [f64],
}

/// The arithmetic of one kind of law on [`LawSlice`] at node `i`, for loops monomorphized per kind.
pub trait ElasticLaw {
    /// Pressure at elastic area `ae` (NaN where the law has no inverse), as [`TubeLaw::pressure`].
    fn pressure(l: &LawSlice, i: usize, ae: f64) -> f64;
    /// The elastic wave speed at pressure `p`, as the law's own (NaN below the Laplace law's zero area).
    fn elastic_wave_speed(l: &LawSlice, i: usize, p: f64) -> f64;
}

/// [`LawKind::Exponential`] at every node.
pub struct Exponential;
/// [`LawKind::Laplace`] at every node.
pub struct Laplace;
/// Each node its own kind.
pub struct Mixed;

impl ElasticLaw for Mixed {
    #[inline(always)]
    fn pressure(l: &LawSlice, i: usize, ae: f64) -> f64 {
        match l.kinds[i] {
            LawKind::Exponential => Exponential::pressure(l, i, ae),
            LawKind::Laplace => Laplace::pressure(l, i, ae),
        }
    }
    #[inline(always)]
    fn elastic_wave_speed(l: &LawSlice, i: usize, p: f64) -> f64 {
        match l.kinds[i] {
            LawKind::Exponential => Exponential::elastic_wave_speed(l, i, p),
            LawKind::Laplace => Laplace::elastic_wave_speed(l, i, p),
        }
    }
}

impl ElasticLaw for Exponential {
    #[inline(always)]
    fn pressure(l: &LawSlice, i: usize, ae: f64) -> f64 {
        let s = l.scale[i] * (ae / l.reference[i]).ln();
        let d = 1.0 - l.b[i] * s;
        if d > 0.0 {
            l.p0[i] + s / d
        } else {
            f64::NAN
        }
    }
    #[inline(always)]
    fn elastic_wave_speed(l: &LawSlice, i: usize, p: f64) -> f64 {
        l.speed0[i] + l.slope[i] * (p - l.p0[i])
    }
}

impl ElasticLaw for Laplace {
    #[inline(always)]
    fn pressure(l: &LawSlice, i: usize, ae: f64) -> f64 {
        // Both sides computed, then selected: a blend, not a branch, in a vectorized loop.
        let p = l.p0[i] + l.scale[i] * (ae.sqrt() - l.reference[i]);
        if ae > 0.0 {
            p
        } else {
            f64::NAN
        }
    }
    #[inline(always)]
    fn elastic_wave_speed(l: &LawSlice, i: usize, p: f64) -> f64 {
        (l.speed0[i] + l.slope[i] * (p - l.p0[i])).sqrt()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    fn law(b: f64) -> TubeLaw {
        TubeLaw::elastic(3.0, 500.0, 133_322.0, b, 1.04)
    }

    #[test]
    fn inverse_is_exact() {
        for b in [0.0, 2e-6, -1e-6] {
            let l = law(b);
            for p_mmhg in [40.0, 80.0, 100.0, 140.0, 200.0] {
                let p = p_mmhg * 1333.22;
                assert_relative_eq!(l.pressure(l.area(p)), p, max_relative = 1e-12);
            }
        }
    }

    #[test]
    fn wave_speed_satisfies_its_definition() {
        // c² = A / (ρ dA/dP), (2.2.8), by central differences.
        for b in [0.0, 2e-6] {
            let l = law(b);
            let p = 120.0 * 1333.22;
            let (a, c) = l.with_creep(1.1, 0.2).area_and_compliance(p);
            assert_relative_eq!(a, l.with_creep(1.1, 0.2).area(p), max_relative = 1e-14);
            assert_relative_eq!(c, l.with_creep(1.1, 0.2).area_compliance(p), max_relative = 1e-14);
            let h = 10.0;
            let dadp = (l.area(p + h) - l.area(p - h)) / (2.0 * h);
            let c = (l.area(p) / (l.rho * dadp)).sqrt();
            assert_relative_eq!(c, l.wave_speed(p), max_relative = 1e-7);
        }
    }

    #[test]
    fn creep_form_inverts_and_stiffens_the_instantaneous_wave() {
        // A = gain·Aᵉ + history: with a steady creep history J·Aᵉ (gain 1) the instantaneous wave speed is
        // √(1 + J) times the elastic law's (DESIGN §10).
        let l = law(0.0);
        let p = 110.0 * 1333.22;
        let j = 1.8681;
        let v = l.with_creep(1.0, j * l.elastic_area(p));
        assert_relative_eq!(v.area(p), (1.0 + j) * l.elastic_area(p), max_relative = 1e-14);
        assert_relative_eq!(v.pressure(v.area(p)), p, max_relative = 1e-12);
        assert_relative_eq!(v.wave_speed(p), 500.0 * (1.0 + j).sqrt(), max_relative = 1e-12);
        let w = l.with_creep(1.07, 0.3);
        assert_relative_eq!(w.pressure(w.area(p)), p, max_relative = 1e-12);
        // The scan's form from the node's area agrees with the law's own.
        for law in [v, w, l] {
            let s = law.wave_speed_of_state(p, law.area(p), law.history);
            assert_relative_eq!(s, law.wave_speed(p), max_relative = 1e-12);
        }
        assert!(!(v.wave_speed_of_state(p, 0.5 * v.history, v.history) > 0.0));
    }

    #[test]
    fn laplace_law_inverts_and_has_its_wave_speed() {
        // P = P0 + β(√A − √A0) with β = (4/3)√π E h0 / A0 (openBF): CCA of Boileau 2015 in CGS.
        let (r0, h0, e, rho) = (0.26485_f64, 0.024, 7.0e6, 1.06);
        let a0 = std::f64::consts::PI * r0 * r0;
        let beta = 4.0 / 3.0 * std::f64::consts::PI.sqrt() * e * h0 / a0;
        let c0 = (beta * a0.sqrt() / (2.0 * rho)).sqrt();
        let l = TubeLaw::laplace(a0, c0, 0.0, rho);
        assert_relative_eq!(l.beta(), beta, max_relative = 1e-12);
        for p in [0.0, 5e4, 1.2e5, 1.8e5] {
            let a = l.area(p);
            assert_relative_eq!(l.pressure(a), p, max_relative = 1e-12, epsilon = 1e-9);
            assert_relative_eq!(p, beta * (a.sqrt() - a0.sqrt()), max_relative = 1e-12, epsilon = 1e-9);
            // c² = β√A/(2ρ), and c² = A/(ρ dA/dP) by central differences.
            assert_relative_eq!(l.wave_speed(p), (beta * a.sqrt() / (2.0 * rho)).sqrt(), max_relative = 1e-12);
            let h = 1.0;
            let dadp = (l.area(p + h) - l.area(p - h)) / (2.0 * h);
            assert_relative_eq!(l.area_compliance(p), dadp, max_relative = 1e-8);
            assert_relative_eq!((a / (rho * dadp)).sqrt(), l.wave_speed(p), max_relative = 1e-8);
        }
        // Creep: the same affine form as the exponential law.
        let v = l.with_creep(1.07, 0.01);
        assert_relative_eq!(v.pressure(v.area(1e5)), 1e5, max_relative = 1e-12);
        assert!(l.pressure(-1.0).is_nan());
    }

    #[test]
    fn law_arrays_do_the_laws_arithmetic() {
        let exp = [law(0.0), law(2e-6), law(-1e-6)];
        let lap = [TubeLaw::laplace(0.5, 600.0, 0.0, 1.06), TubeLaw::laplace(0.2, 900.0, 1e4, 1.06)];
        let (ea, la) = (LawArrays::new(&exp), LawArrays::new(&lap));
        assert_eq!((ea.uniform, la.uniform), (Some(LawKind::Exponential), Some(LawKind::Laplace)));
        let (ea, la) = (ea.slice(0..3), la.slice(0..2));
        for p in [4e4, 1.2e5, 1.8e5] {
            for (i, l) in exp.iter().enumerate() {
                assert_eq!(Exponential::pressure(&ea, i, l.area(p)), l.pressure(l.area(p)));
                assert_relative_eq!(Exponential::elastic_wave_speed(&ea, i, p), l.wave_speed(p), max_relative = 1e-14);
            }
            for (i, l) in lap.iter().enumerate() {
                assert_eq!(Laplace::pressure(&la, i, l.area(p)), l.pressure(l.area(p)));
                assert_relative_eq!(Laplace::elastic_wave_speed(&la, i, p), l.wave_speed(p), max_relative = 1e-14);
            }
        }
        assert!(Laplace::pressure(&la, 0, -1.0).is_nan());
        let mixed = LawArrays::new(&[exp[1], lap[1]]);
        assert_eq!(mixed.uniform, None);
        let mixed = mixed.slice(0..2);
        assert_eq!(Mixed::pressure(&mixed, 0, exp[1].area(1e5)), exp[1].pressure(exp[1].area(1e5)));
        assert_eq!(Mixed::pressure(&mixed, 1, lap[1].area(1e5)), lap[1].pressure(lap[1].area(1e5)));
    }

    #[test]
    fn plain_exponential_when_b_is_zero() {
        let l = law(0.0);
        let p = 90.0 * 1333.22;
        assert_relative_eq!(l.area(p), 3.0 * ((p - l.p0) / (1.04 * 500.0 * 500.0)).exp(), max_relative = 1e-14);
        assert_eq!(l.wave_speed(p), 500.0);
        assert_relative_eq!(l.area(l.p0), l.a0);
    }
}
