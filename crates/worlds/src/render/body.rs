//! Where a vehicle's body is, given its rear-axle state.

use crate::collision::Obb;
use crate::trace::{Geometry, VehicleState};

/// The four corners of a vehicle's body box in world metres, in the order
/// rear-right, front-right, front-left, rear-left (counter-clockwise with y up).
///
/// A state's `(x, y)` is the rear-axle position of the kinematic bicycle. The body is
/// a `vehicle_length × vehicle_width` rectangle aligned with the heading `theta`
/// whose centre lies `wheelbase / 2` ahead of the rear axle, i.e. midway between the
/// axles; with the defaults (length 2.5 m, wheelbase 1.7 m) the body overhangs each
/// axle by 0.4 m. The placement is the world's own ([`Obb::at_rear_axle`]), so a
/// frame shows bodies exactly where the collision checks put them.
pub fn body_corners(state: &VehicleState, geometry: &Geometry, wheelbase: f64) -> [(f64, f64); 4] {
    body(state, geometry, wheelbase).corners()
}

/// The centre of the body box: `wheelbase / 2` ahead of the rear axle `(x, y)` along
/// the heading, i.e. midway between the axles (see [`body_corners`]).
pub fn body_centre(state: &VehicleState, wheelbase: f64) -> (f64, f64) {
    let (sin, cos) = state.theta.sin_cos();
    let body = Obb::at_rear_axle((state.x, state.y), (cos, sin), wheelbase, 0.0, 0.0);
    (body.cx, body.cy)
}

/// The body box of a traced vehicle state.
fn body(state: &VehicleState, geometry: &Geometry, wheelbase: f64) -> Obb {
    let (sin, cos) = state.theta.sin_cos();
    Obb::at_rear_axle(
        (state.x, state.y),
        (cos, sin),
        wheelbase,
        geometry.vehicle_length,
        geometry.vehicle_width,
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    fn geometry() -> Geometry {
        Geometry {
            intersection: [-4.0, 4.0, -4.0, 4.0],
            stop_regions: vec![],
            lane_width: 4.0,
            extent: [-50.0, 50.0, -50.0, 50.0],
            vehicle_length: 2.5,
            vehicle_width: 1.7,
        }
    }

    fn close(a: (f64, f64), b: (f64, f64)) -> bool {
        (a.0 - b.0).abs() < 1e-12 && (a.1 - b.1).abs() < 1e-12
    }

    #[test]
    fn body_centre_is_half_a_wheelbase_ahead_of_the_rear_axle() {
        let s = VehicleState {
            x: 10.0,
            y: -2.0,
            theta: 0.0,
            v: 0.0,
            psi: 0.0,
        };
        let c = body_corners(&s, &geometry(), 1.7);
        assert!(close(c[0], (10.85 - 1.25, -2.85)));
        assert!(close(c[1], (10.85 + 1.25, -2.85)));
        assert!(close(c[2], (10.85 + 1.25, -2.0 + 0.85)));
        assert!(close(c[3], (10.85 - 1.25, -2.0 + 0.85)));
        assert!(close(body_centre(&s, 1.7), (10.85, -2.0)));
    }

    #[test]
    fn heading_down_puts_the_front_below_the_rear_axle() {
        let s = VehicleState {
            x: 2.0,
            y: 20.0,
            theta: -std::f64::consts::FRAC_PI_2,
            v: 0.0,
            psi: 0.0,
        };
        let c = body_corners(&s, &geometry(), 1.7);
        // Front corners are at y = 20 - 0.85 - 1.25; the body spans x = 2 ± 0.85.
        assert!(close(c[1], (2.0 - 0.85, 20.0 - 2.1)));
        assert!(close(c[2], (2.0 + 0.85, 20.0 - 2.1)));
        assert!(close(c[0], (2.0 - 0.85, 20.0 + 0.4)));
    }
}
