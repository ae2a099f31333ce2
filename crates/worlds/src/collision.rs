//! Vehicle bodies as oriented boxes and their overlap by the separating axis test.

use crate::dynamics::VehicleState;
use crate::geometry::Aabb;
use crate::scenario::VehicleParams;

/// A vehicle's body: an oriented box.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Obb {
    /// Centre x, m.
    pub cx: f64,
    /// Centre y, m.
    pub cy: f64,
    /// Unit vector along the length (the heading): (cos θ, sin θ).
    pub axis: (f64, f64),
    /// Half the length, m.
    pub half_length: f64,
    /// Half the width, m.
    pub half_width: f64,
}

impl Obb {
    /// The body of a vehicle in `state`: centred midway between the axles
    /// (`wheelbase / 2` ahead of the rear axle), `length` × `width`.
    #[inline]
    pub fn of_vehicle(state: &VehicleState, params: &VehicleParams) -> Obb {
        let (sin, cos) = state.theta.sin_cos();
        Obb::with_direction(state, (cos, sin), params)
    }

    /// As [`Obb::of_vehicle`] with the heading's direction `(cos θ, sin θ)` known.
    #[inline]
    pub fn with_direction(state: &VehicleState, axis: (f64, f64), params: &VehicleParams) -> Obb {
        Obb::at_rear_axle(
            (state.x, state.y),
            axis,
            params.wheelbase,
            params.length,
            params.width,
        )
    }

    /// The one placement of a vehicle's body: the rear axle at `rear_axle`, heading
    /// along the unit vector `axis`; the `length` × `width` box is centred
    /// `wheelbase / 2` ahead of the rear axle, i.e. midway between the axles. The
    /// world's collision checks and the renderer both place bodies through it.
    #[inline]
    pub fn at_rear_axle(
        rear_axle: (f64, f64),
        axis: (f64, f64),
        wheelbase: f64,
        length: f64,
        width: f64,
    ) -> Obb {
        let off = wheelbase / 2.0;
        Obb {
            cx: rear_axle.0 + off * axis.0,
            cy: rear_axle.1 + off * axis.1,
            axis,
            half_length: length / 2.0,
            half_width: width / 2.0,
        }
    }

    /// The centre of the front bumper.
    #[inline]
    pub fn front(&self) -> (f64, f64) {
        (
            self.cx + self.half_length * self.axis.0,
            self.cy + self.half_length * self.axis.1,
        )
    }

    /// The centre of the rear bumper.
    #[inline]
    pub fn rear(&self) -> (f64, f64) {
        (
            self.cx - self.half_length * self.axis.0,
            self.cy - self.half_length * self.axis.1,
        )
    }

    /// The four corners: rear-right, front-right, front-left, rear-left.
    pub fn corners(&self) -> [(f64, f64); 4] {
        let (ux, uy) = self.axis;
        let (lx, ly) = (ux * self.half_length, uy * self.half_length);
        let (wx, wy) = (-uy * self.half_width, ux * self.half_width);
        [
            (self.cx - lx - wx, self.cy - ly - wy),
            (self.cx + lx - wx, self.cy + ly - wy),
            (self.cx + lx + wx, self.cy + ly + wy),
            (self.cx - lx + wx, self.cy - ly + wy),
        ]
    }

    /// Half the extent of the box's projection on the unit axis `n`.
    #[inline]
    fn radius_on(&self, n: (f64, f64)) -> f64 {
        let (ux, uy) = self.axis;
        self.half_length * (ux * n.0 + uy * n.1).abs()
            + self.half_width * (-uy * n.0 + ux * n.1).abs()
    }

    /// Radius of the circle around the centre that contains the box.
    #[inline]
    pub fn bounding_radius(&self) -> f64 {
        (self.half_length * self.half_length + self.half_width * self.half_width).sqrt()
    }

    /// Whether the two boxes overlap (touching counts as apart): separating axis test
    /// over both boxes' edge normals, after a cheap bounding-circle rejection.
    pub fn overlaps(&self, other: &Obb) -> bool {
        let (dx, dy) = (other.cx - self.cx, other.cy - self.cy);
        let reach = self.bounding_radius() + other.bounding_radius();
        if dx * dx + dy * dy >= reach * reach {
            return false;
        }
        let (ux, uy) = self.axis;
        let (vx, vy) = other.axis;
        for n in [(ux, uy), (-uy, ux), (vx, vy), (-vy, vx)] {
            let dist = (dx * n.0 + dy * n.1).abs();
            if dist >= self.radius_on(n) + other.radius_on(n) {
                return false;
            }
        }
        true
    }

    /// Whether the box overlaps the axis-aligned box `b` (touching counts as apart).
    pub fn overlaps_aabb(&self, b: &Aabb) -> bool {
        let other = Obb {
            cx: (b.xmin + b.xmax) / 2.0,
            cy: (b.ymin + b.ymax) / 2.0,
            axis: (1.0, 0.0),
            half_length: (b.xmax - b.xmin) / 2.0,
            half_width: (b.ymax - b.ymin) / 2.0,
        };
        self.overlaps(&other)
    }

    /// Whether all four corners lie in the closed box `b`.
    pub fn inside_aabb(&self, b: &Aabb) -> bool {
        self.corners().iter().all(|&(x, y)| b.contains(x, y))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::FRAC_PI_4;

    fn obb(cx: f64, cy: f64, theta: f64) -> Obb {
        Obb {
            cx,
            cy,
            axis: (theta.cos(), theta.sin()),
            half_length: 1.25,
            half_width: 0.85,
        }
    }

    #[test]
    fn overlapping_pairs() {
        // same place
        assert!(obb(0.0, 0.0, 0.0).overlaps(&obb(0.0, 0.0, 1.0)));
        // nose to tail, 0.1 m of overlap
        assert!(obb(0.0, 0.0, 0.0).overlaps(&obb(2.4, 0.0, 0.0)));
        // crossing at right angles
        assert!(obb(0.0, 0.0, 0.0).overlaps(&obb(1.5, 0.0, std::f64::consts::FRAC_PI_2)));
        // a rotated corner poking into the side
        assert!(obb(0.0, 0.0, 0.0).overlaps(&obb(0.0, 2.2, FRAC_PI_4)));
    }

    #[test]
    fn separated_pairs() {
        // nose to tail, 0.1 m apart
        assert!(!obb(0.0, 0.0, 0.0).overlaps(&obb(2.6, 0.0, 0.0)));
        // side by side in adjacent lanes
        assert!(!obb(0.0, 0.0, 0.0).overlaps(&obb(0.0, 4.0, 0.0)));
        // rotated, inside the bounding circles but separated along a box normal:
        // the corner of the 45° box reaches 0.85 + (1.25 + 0.85)/√2 ≈ 2.33 m from
        // its centre along y
        assert!(!obb(0.0, 0.0, 0.0).overlaps(&obb(0.0, 2.4, FRAC_PI_4)));
        // only separable along the rotated box's own axis (not the first box's)
        let a = obb(0.0, 0.0, 0.0);
        let b = obb(1.77, 1.77, FRAC_PI_4 + std::f64::consts::FRAC_PI_2);
        assert!(!a.overlaps(&b));
        assert!(!b.overlaps(&a));
    }

    #[test]
    fn boxes_against_the_intersection_square() {
        let square = Aabb {
            xmin: -4.0,
            xmax: 4.0,
            ymin: -4.0,
            ymax: 4.0,
        };
        assert!(obb(-5.0, 2.0, 0.0).overlaps_aabb(&square));
        assert!(!obb(-5.3, 2.0, 0.0).overlaps_aabb(&square));
        assert!(obb(0.0, 0.0, 0.0).inside_aabb(&square));
        assert!(!obb(-3.0, 0.0, 0.0).inside_aabb(&square));
    }

    #[test]
    fn body_sits_half_a_wheelbase_ahead_of_the_rear_axle() {
        let p = VehicleParams::default();
        let s = VehicleState {
            x: 10.0,
            y: -2.0,
            theta: 0.0,
            v: 0.0,
            psi: 0.0,
        };
        let b = Obb::of_vehicle(&s, &p);
        assert!((b.cx - 10.85).abs() < 1e-12);
        assert!((b.front().0 - 12.1).abs() < 1e-12 && (b.rear().0 - 9.6).abs() < 1e-12);
    }
}
