//! Kinematic bicycle dynamics integrated with RK4.
//!
//! State (x, y, θ, v, ψ) with (x, y) the rear axle:
//! ẋ = v cos θ, ẏ = v sin θ, θ̇ = v tan ψ / L, v̇ = a, ψ̇ = ω,
//! inputs a (acceleration) and ω (steering-angle rate), held constant over a step.
//!
//! Bounds. An input is first clipped to its box (`-max_braking ≤ a ≤ max_acceleration`,
//! `|ω| ≤ max_steering_rate`), then shortened so that the state bounds are met
//! exactly at the end of the step: `a ≥ -v/dt` (the car stops, never reverses) and
//! `|ψ + ω dt| ≤ max_steering`. Because v and ψ are linear in time under constant
//! inputs, RK4 integrates them exactly, so the bounds hold throughout the step and
//! the *applied* input reproduces the next state. A NaN or infinite input is an
//! [`ActionError`], never a silent state corruption.

pub use crate::trace::{Action, VehicleState};

use crate::scenario::VehicleParams;

/// Why an action was refused.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum ActionError {
    /// An input is NaN or infinite.
    #[error("action input `{input}` is not a finite number: {value}")]
    NotFinite {
        /// `acc` or `psi_dot`.
        input: &'static str,
        /// The offending value.
        value: f64,
    },
    /// The episode has already ended; call `reset` first.
    #[error("the episode is over ({outcome}); reset the world before stepping")]
    EpisodeOver {
        /// The outcome it ended with.
        outcome: &'static str,
    },
}

/// Rejects a NaN or infinite input.
pub fn check_finite(action: Action) -> Result<(), ActionError> {
    if !action.acc.is_finite() {
        return Err(ActionError::NotFinite {
            input: "acc",
            value: action.acc,
        });
    }
    if !action.psi_dot.is_finite() {
        return Err(ActionError::NotFinite {
            input: "psi_dot",
            value: action.psi_dot,
        });
    }
    Ok(())
}

/// The input actually applied from `state`: `action` clipped to its box, then
/// shortened so that `v ≥ 0` and `|ψ| ≤ max_steering` hold at the end of the step.
/// Errors on a NaN or infinite input.
pub fn applied_action(
    state: &VehicleState,
    action: Action,
    params: &VehicleParams,
    dt: f64,
) -> Result<Action, ActionError> {
    check_finite(action)?;
    // `max` then `min` rather than `clamp`: never a panic, whatever the state
    let acc = action
        .acc
        .max(-params.max_braking)
        .min(params.max_acceleration)
        .max(-state.v.max(0.0) / dt);
    let rate = action
        .psi_dot
        .max(-params.max_steering_rate)
        .min(params.max_steering_rate);
    let psi_dot = rate
        .max((-params.max_steering - state.psi) / dt)
        .min((params.max_steering - state.psi) / dt);
    Ok(Action { acc, psi_dot })
}

/// The time derivative of (x, y, θ, v, ψ).
#[inline]
fn derivative(s: [f64; 5], action: Action, wheelbase: f64) -> [f64; 5] {
    let (sin, cos) = s[2].sin_cos();
    [
        s[3] * cos,
        s[3] * sin,
        s[3] * s[4].tan() / wheelbase,
        action.acc,
        action.psi_dot,
    ]
}

/// One RK4 step of length `dt` from `state` under the (already applied) `action`.
/// The results are clamped to `v ≥ 0`, `|ψ| ≤ max_steering` against rounding only.
pub fn rk4_step(
    state: &VehicleState,
    action: Action,
    params: &VehicleParams,
    dt: f64,
) -> VehicleState {
    let s0 = [state.x, state.y, state.theta, state.v, state.psi];
    let l = params.wheelbase;
    let add = |a: [f64; 5], k: [f64; 5], h: f64| {
        [
            a[0] + h * k[0],
            a[1] + h * k[1],
            a[2] + h * k[2],
            a[3] + h * k[3],
            a[4] + h * k[4],
        ]
    };
    let k1 = derivative(s0, action, l);
    let k2 = derivative(add(s0, k1, dt / 2.0), action, l);
    let k3 = derivative(add(s0, k2, dt / 2.0), action, l);
    let k4 = derivative(add(s0, k3, dt), action, l);
    let mut next = [0.0; 5];
    for i in 0..5 {
        next[i] = s0[i] + dt / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
    }
    VehicleState {
        x: next[0],
        y: next[1],
        theta: next[2],
        v: next[3].max(0.0),
        psi: next[4].max(-params.max_steering).min(params.max_steering),
    }
}

/// The RK4 step of a vehicle that drives straight (ψ = 0 and ω = 0), in closed form:
/// with θ constant RK4 is exact, so this equals [`rk4_step`] without the trigonometry.
/// `(cos, sin)` is the heading's direction.
#[inline]
pub fn straight_step(state: &VehicleState, acc: f64, dir: (f64, f64), dt: f64) -> VehicleState {
    let ds = state.v * dt + 0.5 * acc * dt * dt;
    VehicleState {
        x: state.x + dir.0 * ds,
        y: state.y + dir.1 * ds,
        theta: state.theta,
        v: (state.v + acc * dt).max(0.0),
        psi: state.psi,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn params() -> VehicleParams {
        VehicleParams::default()
    }

    fn state(v: f64, psi: f64) -> VehicleState {
        VehicleState {
            x: 1.0,
            y: -2.0,
            theta: 0.3,
            v,
            psi,
        }
    }

    #[test]
    fn straight_line_matches_constant_acceleration_closed_form() {
        let p = params();
        let dt = 0.1;
        let mut s = state(3.0, 0.0);
        let a = 1.5;
        for _ in 0..50 {
            let act = applied_action(
                &s,
                Action {
                    acc: a,
                    psi_dot: 0.0,
                },
                &p,
                dt,
            )
            .unwrap();
            s = rk4_step(&s, act, &p, dt);
        }
        let t: f64 = 5.0;
        let dist = 3.0 * t + 0.5 * a * t * t;
        assert!((s.x - (1.0 + dist * 0.3f64.cos())).abs() < 1e-9, "{s:?}");
        assert!((s.y - (-2.0 + dist * 0.3f64.sin())).abs() < 1e-9);
        assert!((s.v - (3.0 + a * t)).abs() < 1e-12);
        assert_eq!(s.theta, 0.3);
        // the closed-form straight step agrees with RK4
        let a2 = Action {
            acc: -1.0,
            psi_dot: 0.0,
        };
        let r = rk4_step(&s, a2, &p, dt);
        let q = straight_step(&s, -1.0, (0.3f64.cos(), 0.3f64.sin()), dt);
        assert!(
            (r.x - q.x).abs() < 1e-12 && (r.y - q.y).abs() < 1e-12 && (r.v - q.v).abs() < 1e-12
        );
    }

    #[test]
    fn constant_turn_follows_the_circle_of_radius_l_over_tan_psi() {
        let p = params();
        let dt = 0.1;
        let (v, psi) = (5.0, 0.2);
        let mut s = VehicleState {
            x: 0.0,
            y: 0.0,
            theta: 0.0,
            v,
            psi,
        };
        for _ in 0..40 {
            s = rk4_step(
                &s,
                Action {
                    acc: 0.0,
                    psi_dot: 0.0,
                },
                &p,
                dt,
            );
        }
        let r = p.wheelbase / psi.tan();
        let omega = v / r;
        let t = 4.0;
        assert!((s.theta - omega * t).abs() < 1e-9);
        assert!((s.x - r * (omega * t).sin()).abs() < 1e-6, "{s:?}");
        assert!((s.y - r * (1.0 - (omega * t).cos())).abs() < 1e-6, "{s:?}");
        assert!((s.v - v).abs() < 1e-12 && (s.psi - psi).abs() < 1e-12);
    }

    #[test]
    fn inputs_are_clipped_to_their_bounds() {
        let p = params();
        let s = state(5.0, 0.0);
        let a = applied_action(
            &s,
            Action {
                acc: 10.0,
                psi_dot: -7.0,
            },
            &p,
            0.1,
        )
        .unwrap();
        assert_eq!(
            a,
            Action {
                acc: 2.0,
                psi_dot: -1.0
            }
        );
        let a = applied_action(
            &s,
            Action {
                acc: -10.0,
                psi_dot: 7.0,
            },
            &p,
            0.1,
        )
        .unwrap();
        assert_eq!(
            a,
            Action {
                acc: -2.0,
                psi_dot: 1.0
            }
        );
    }

    #[test]
    fn speed_never_goes_negative_and_steering_stays_bounded() {
        let p = params();
        let dt = 0.1;
        let mut s = state(0.5, p.max_steering - 0.05);
        for _ in 0..20 {
            let a = applied_action(
                &s,
                Action {
                    acc: -2.0,
                    psi_dot: 1.0,
                },
                &p,
                dt,
            )
            .unwrap();
            s = rk4_step(&s, a, &p, dt);
            assert!(s.v >= 0.0 && s.psi <= p.max_steering + 1e-15, "{s:?}");
        }
        assert_eq!(s.v, 0.0);
        assert!((s.psi - p.max_steering).abs() < 1e-12);
        // stopped: a braking input is applied as zero, the car does not move
        let a = applied_action(
            &s,
            Action {
                acc: -2.0,
                psi_dot: 0.0,
            },
            &p,
            dt,
        )
        .unwrap();
        assert_eq!(a.acc, 0.0);
        let n = rk4_step(&s, a, &p, dt);
        assert_eq!((n.x, n.y), (s.x, s.y));
    }

    #[test]
    fn nan_and_infinite_inputs_are_errors() {
        let p = params();
        let s = state(1.0, 0.0);
        let e = applied_action(
            &s,
            Action {
                acc: f64::NAN,
                psi_dot: 0.0,
            },
            &p,
            0.1,
        )
        .unwrap_err();
        assert!(matches!(e, ActionError::NotFinite { input: "acc", .. }));
        let e = applied_action(
            &s,
            Action {
                acc: 0.0,
                psi_dot: f64::INFINITY,
            },
            &p,
            0.1,
        )
        .unwrap_err();
        assert!(matches!(
            e,
            ActionError::NotFinite {
                input: "psi_dot",
                ..
            }
        ));
        assert!(e.to_string().contains("psi_dot"));
    }
}
