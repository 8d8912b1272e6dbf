//! The outgoing characteristic at a segment end, which couples every boundary condition to the interior
//! (Section 2.3.4, (2.3.30)–(2.3.40)).
//!
//! Along dx/dt = u ± c the equations of motion reduce to
//!
//! du ± dP/(ρc) + [F ± (c/A)(u ∂A/∂x|_P + Ψ)] dt = 0,
//!
//! the thesis's (2.3.30) written in pressure, with the taper term u ∂A/∂x|_P that (2.3.30) leaves out (it is what
//! makes Lighthill's/Green's law hold at a boundary of a tapered segment). The foot of the characteristic is found
//! from the time-n state by linear interpolation between the end node and its neighbour, with the speed averaged
//! between foot and end as in (2.3.34); the relation is then integrated to the new time level:
//!
//! u' = u* − σ·g·(P' − P*),   with σ = +1 at a distal end, −1 at a proximal end, g = 1/(ρc̄).

use super::fields::{NodeFields, StepInputs};
use super::interior::friction;

/// Which end of a segment.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum End {
    Proximal,
    Distal,
}

/// The linear relation between velocity and pressure at a segment end at the new time level.
#[derive(Debug, Clone, Copy)]
pub struct Characteristic {
    pub u_star: f64,
    pub p_star: f64,
    /// g = 1/(ρc̄).
    pub g: f64,
    /// σ: +1 at a distal end (forward characteristic), −1 at a proximal end.
    pub sigma: f64,
}

impl Characteristic {
    /// Velocity at the end for pressure `p` at the new time level.
    #[inline]
    pub fn velocity(&self, p: f64) -> f64 {
        self.u_star - self.sigma * self.g * (p - self.p_star)
    }

    /// d(velocity)/d(pressure).
    #[inline]
    pub fn du_dp(&self) -> f64 {
        -self.sigma * self.g
    }
}

/// The outgoing characteristic at `end` of segment `s` over the step `step`, from the time-n fields `old` (the
/// wall's creep and the friction memory at time n in `step.memory`).
pub fn outgoing(step: &StepInputs, s: usize, end: End, old: &NodeFields) -> Characteristic {
    let StepInputs { model, phi, pv, dt, memory: mem } = *step;
    let NodeFields { u, a, p } = *old;
    let seg = &model.segments[s];
    let (i, nb, sigma) = match end {
        End::Distal => (seg.offset + seg.nodes - 1, seg.offset + seg.nodes - 2, 1.0),
        End::Proximal => (seg.offset, seg.offset + 1, -1.0),
    };
    let li = model.law[i].with_creep(mem.creep_gain_now[i], mem.creep_history_now[i]);
    let lnb = model.law[nb].with_creep(mem.creep_gain_now[nb], mem.creep_history_now[nb]);
    // The wave speeds of the time-n state at the end and its neighbour (A = Aᵉ + creep history there).
    let c_end = li.wave_speed_of_state(p[i], a[i], li.history);
    let c_nb = lnb.wave_speed_of_state(p[nb], a[nb], lnb.history);
    // Speed of the characteristic at the end, then averaged with the foot's (2.3.34).
    let speed = |u: f64, c: f64| (u + sigma * c) * sigma; // positive toward the end
    let mut theta = (speed(u[i], c_end) * dt / seg.dx).clamp(0.0, 1.0);
    for _ in 0..2 {
        let uf = u[i] + theta * (u[nb] - u[i]);
        let cf = c_end + theta * (c_nb - c_end);
        theta = (0.5 * (speed(u[i], c_end) + speed(uf, cf)) * dt / seg.dx).clamp(0.0, 1.0);
    }
    let lerp = |x: &[f64]| x[i] + theta * (x[nb] - x[i]);
    let (uf, af, pf) = (lerp(u), lerp(a), lerp(p));
    let cf = c_end + theta * (c_nb - c_end);
    let phif = phi[i] + theta * (phi[nb] - phi[i]);
    // ∂A/∂x at constant pressure, from the two nodes' tube laws, oriented along +x.
    let da_dx = (li.area(pf) - lnb.area(pf)) / seg.dx * sigma;
    let conv = mem.friction_now[i] + theta * (mem.friction_now[nb] - mem.friction_now[i]);
    let source = friction(model, uf, af, conv) + sigma * (cf / af) * (uf * da_dx + phif * (pf - pv));
    let c_bar = 0.5 * (cf + c_end);
    Characteristic { u_star: uf - dt * source, p_star: pf, g: 1.0 / (model.rho * c_bar), sigma }
}

/// The half cell (½dx) between a segment's end node and its first interface, through which a boundary exchanges
/// mass with the interior. The interior scheme passes exactly `interface_flux` through the interface, so a boundary
/// that takes its face flux from [`HalfCell::face_flux`] conserves volume to round-off: every boundary's control
/// volume includes the half cells of the segments it joins (DESIGN-NOTES.md).
#[derive(Debug, Clone, Copy)]
pub struct HalfCell {
    pub end: End,
    /// The interior scheme's flux through the first (proximal end) or last (distal end) interface (cm³/s).
    pub interface_flux: f64,
    /// ½dx (cm).
    pub half_dx: f64,
    /// End node area at time n (cm²).
    pub a_old: f64,
    /// Leakage out of the half cell, ½dx·Φ·(Pⁿ − Pv) (cm³/s).
    pub leakage: f64,
}

impl HalfCell {
    /// The half cell at `end` of segment `s` at the start of the step `step`, from the time-n fields `old`.
    pub fn new(step: &StepInputs, s: usize, end: End, interface_flux: f64, old: &NodeFields) -> HalfCell {
        let seg = &step.model.segments[s];
        let i = match end {
            End::Proximal => seg.offset,
            End::Distal => seg.offset + seg.nodes - 1,
        };
        let half_dx = 0.5 * seg.dx;
        let (a, p) = (old.a, old.p);
        HalfCell { end, interface_flux, half_dx, a_old: a[i], leakage: half_dx * step.phi[i] * (p[i] - step.pv) }
    }

    /// Flux through the end face (cm³/s, in the segment's +x direction) when the end node's area becomes `a_new`:
    /// what the half cell's mass balance leaves for the boundary.
    #[inline]
    pub fn face_flux(&self, a_new: f64, dt: f64) -> f64 {
        let storage = self.half_dx * (a_new - self.a_old) / dt;
        match self.end {
            End::Distal => self.interface_flux - storage - self.leakage,
            End::Proximal => self.interface_flux + storage + self.leakage,
        }
    }

    /// d(face flux)/d(area).
    #[inline]
    pub fn dflux_da(&self, dt: f64) -> f64 {
        match self.end {
            End::Distal => -self.half_dx / dt,
            End::Proximal => self.half_dx / dt,
        }
    }
}
