//! Integer-order sliding-mode control on skyhook surfaces, heave and pitch (paper-notes C1, C3).
//!
//! The paper's reference (absolute body heave held at 0) is infeasible because the road elevation
//! wanders by decimetres. We track the skyhook ideal instead: a body at rest in inertial space,
//! apart from slow motion below the corner `ω_hp` of a high-pass filter. For each body coordinate
//! `q` (heave `zs` in m, pitch `φ` in rad) with rate `v`:
//!
//! - `e = HP(q)`, the high-passed position, kept as the filter state `ė = v − ω_hp e`;
//! - the surface `s = ė + λ e` (a velocity: m/s or rad/s);
//! - `ṡ = a + (λ − ω_hp) ė`, with `a` the measured body acceleration (m/s² or rad/s²);
//! - the reaching law `ṡ* = −ε s − k sat(s/Φ)`, with the switching gain `k` chosen from outside.
//!
//! The commanded heave force and pitch moment are `U = m ṡ*` and `M = I ṡ*_φ`, split over the
//! actuators by the inverse of `[1 1; −a b]`. The equivalent-control term that would cancel the
//! passive springs is left out on purpose: the springs keep the body on the road at low
//! frequency, which is what makes the surface feasible within the travel limit; what remains is
//! a boundary-layer SMC acting as a nonlinear skyhook damper.
use super::GainScheduledLaw;
use crate::car::Car;
use crate::error::{positive, Result};
use crate::plant::{HEAVE_RATE, PITCH_RATE};

/// Tuning of [`Smc`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SmcParams {
    /// Surface slope `λ`, 1/s.
    pub lambda: f64,
    /// High-pass corner `ω_hp` of the position error, rad/s.
    pub hp_corner: f64,
    /// Linear reaching rate `ε`, 1/s.
    pub epsilon: f64,
    /// Boundary-layer widths `[Φ_heave (m/s), Φ_pitch (rad/s)]`.
    pub boundary: [f64; 2],
}

impl Default for SmcParams {
    fn default() -> Self {
        SmcParams {
            lambda: 2.0,
            hp_corner: 2.0 * std::f64::consts::PI * 0.2,
            epsilon: 5.0,
            boundary: [0.05, 0.05],
        }
    }
}

impl SmcParams {
    /// Check every field.
    pub fn validate(&self) -> Result<()> {
        positive("smc.lambda", self.lambda)?;
        positive("smc.hp_corner", self.hp_corner)?;
        positive("smc.epsilon", self.epsilon)?;
        positive("smc.boundary_heave", self.boundary[0])?;
        positive("smc.boundary_pitch", self.boundary[1])?;
        Ok(())
    }
}

/// The integer-order SMC law described in the module docs.
#[derive(Debug, Clone, Default)]
pub struct Smc {
    params: SmcParams,
    /// High-passed positions `[e_heave (m), e_pitch (rad)]`.
    hp: [f64; 2],
}

impl Smc {
    /// A law with tuning `params` (validated by the caller).
    pub fn new(params: SmcParams) -> Self {
        Smc { params, hp: [0.0; 2] }
    }

    #[inline]
    fn surfaces(&self, car: &Car) -> [f64; 4] {
        let x = car.state();
        let acc = [car.last().outputs.body_acc, car.last().outputs.pitch_acc];
        let rate = [x[HEAVE_RATE], x[PITCH_RATE]];
        let p = &self.params;
        let mut out = [0.0; 4];
        for i in 0..2 {
            let de = rate[i] - p.hp_corner * self.hp[i];
            out[i] = de + p.lambda * self.hp[i];
            out[i + 2] = acc[i] + (p.lambda - p.hp_corner) * de;
        }
        out
    }
}

impl GainScheduledLaw for Smc {
    fn reset(&mut self) {
        self.hp = [0.0; 2];
    }

    #[inline]
    fn force(&mut self, car: &Car, gains: [f64; 2], dt: f64) -> [f64; 2] {
        let x = car.state();
        // Exact discretisation of ė = v − ω e with v held over the period; e starts at 0 at the
        // episode start, so it is the high-passed position relative to the start.
        let decay = (-self.params.hp_corner * dt).exp();
        let rate = [x[HEAVE_RATE], x[PITCH_RATE]];
        for (e, v) in self.hp.iter_mut().zip(rate) {
            *e = decay * *e + (1.0 - decay) / self.params.hp_corner * v;
        }
        let s = self.surfaces(car);
        let p = car.params();
        let target: [f64; 2] = std::array::from_fn(|i| {
            let sat = (s[i] / self.params.boundary[i]).clamp(-1.0, 1.0);
            -self.params.epsilon * s[i] - gains[i].max(0.0) * sat
        });
        let heave = p.body_mass * target[0];
        let moment = p.pitch_inertia * target[1];
        let l = p.a + p.b;
        [(p.b * heave - moment) / l, (p.a * heave + moment) / l]
    }

    fn sliding(&self, car: &Car) -> [f64; 4] {
        self.surfaces(car)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fault::Fault;
    use crate::params::Params;
    use crate::road::RoadSpec;

    #[test]
    fn forces_oppose_the_surface_and_produce_the_commanded_moment() {
        let road = RoadSpec::Flat { speed_mps: 10.0 };
        let mut car = Car::new(Params::default(), &road, Fault::default(), 1e-3, 0).unwrap();
        let mut x = *car.state();
        x[HEAVE_RATE] = 0.2;
        car.reset(0, x);
        let mut law = Smc::new(SmcParams::default());
        let u = law.force(&car, [1.0, 1.0], 0.01);
        let s = law.sliding(&car);
        assert!(s[0] > 0.0);
        assert!(u[0] + u[1] < 0.0, "heave force must oppose s: {u:?}");
        let p = car.params();
        assert!((-p.a * u[0] + p.b * u[1]).abs() < 1e-9, "no pitch surface, no moment");
    }
}
