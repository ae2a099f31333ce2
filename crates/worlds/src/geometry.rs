//! Road geometry: the two one-way roads, their lanes, the stop regions and the
//! intersection square.
//!
//! The horizontal road is driven towards +x, the vertical road towards -y. Each
//! has two lanes of `lane_width`; the intersection is the square `[-w, w]²` with
//! `w = lane_width` (one road width is two lanes). A road's own frame is `(s, d)`:
//! `s` runs along the driving direction (`s = x` horizontally, `s = -y` vertically;
//! `s = 0` at the intersection's centre) and `d` is the offset to the left of the
//! driving direction (`d = y` horizontally, `d = x` vertically). Driving towards
//! +x, the left lane is the upper one (y > 0); driving towards -y it is the one at
//! x > 0.

use serde::{Deserialize, Serialize};

use crate::scenario::Scenario;
use crate::trace::Geometry;

/// One of the two one-way roads.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Route {
    /// The horizontal road, driven towards +x (the ego's road).
    Horizontal,
    /// The vertical road, driven towards -y.
    Vertical,
}

/// One of a road's two lanes, named as seen in the driving direction.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Lane {
    /// The lane on the right of the driving direction (d < 0).
    Right,
    /// The lane on the left of the driving direction (d > 0).
    Left,
}

impl Lane {
    /// The other lane.
    pub fn other(self) -> Lane {
        match self {
            Lane::Right => Lane::Left,
            Lane::Left => Lane::Right,
        }
    }
}

/// An axis-aligned box in metres.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Aabb {
    /// Smallest x, m.
    pub xmin: f64,
    /// Largest x, m.
    pub xmax: f64,
    /// Smallest y, m.
    pub ymin: f64,
    /// Largest y, m.
    pub ymax: f64,
}

impl Aabb {
    /// Whether the point lies in the closed box.
    pub fn contains(&self, x: f64, y: f64) -> bool {
        x >= self.xmin && x <= self.xmax && y >= self.ymin && y <= self.ymax
    }

    /// The box as `[xmin, xmax, ymin, ymax]` (the trace's layout).
    pub fn to_array(&self) -> [f64; 4] {
        [self.xmin, self.xmax, self.ymin, self.ymax]
    }
}

/// The road layout derived from a [`Scenario`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Road {
    /// Width of one lane, m.
    pub lane_width: f64,
    /// Length of each road on each side of the centre, m.
    pub half_length: f64,
    /// Length of a stop region, m.
    pub stop_region_length: f64,
    /// Half-size of the intersection square (one road width), m.
    pub intersection_half: f64,
}

impl Road {
    /// The layout of `scenario`.
    pub fn new(scenario: &Scenario) -> Road {
        Road {
            lane_width: scenario.road.lane_width,
            half_length: scenario.road.half_length,
            stop_region_length: scenario.road.stop_region_length,
            intersection_half: scenario.intersection_half(),
        }
    }

    /// The driving direction of `route`, rad.
    pub fn heading(route: Route) -> f64 {
        match route {
            Route::Horizontal => 0.0,
            Route::Vertical => -std::f64::consts::FRAC_PI_2,
        }
    }

    /// World point `(x, y)` in `route`'s frame `(s, d)`.
    pub fn to_road(route: Route, x: f64, y: f64) -> (f64, f64) {
        match route {
            Route::Horizontal => (x, y),
            Route::Vertical => (-y, x),
        }
    }

    /// `route`'s frame point `(s, d)` in the world.
    pub fn from_road(route: Route, s: f64, d: f64) -> (f64, f64) {
        match route {
            Route::Horizontal => (s, d),
            Route::Vertical => (d, -s),
        }
    }

    /// The lateral offset `d` of `lane`'s centre line, m.
    pub fn lane_centre(&self, lane: Lane) -> f64 {
        match lane {
            Lane::Right => -self.lane_width / 2.0,
            Lane::Left => self.lane_width / 2.0,
        }
    }

    /// The lane containing lateral offset `d`, or `None` off the road's width.
    pub fn lane_of(&self, d: f64) -> Option<Lane> {
        if d.abs() > self.lane_width {
            None
        } else if d > 0.0 {
            Some(Lane::Left)
        } else {
            Some(Lane::Right)
        }
    }

    /// `s` of the intersection's entry line (where each road enters the square), m.
    pub fn entry(&self) -> f64 {
        -self.intersection_half
    }

    /// `s` of the intersection's exit line, m.
    pub fn exit(&self) -> f64 {
        self.intersection_half
    }

    /// `s` where the stop region begins (it ends at the entry line), m.
    pub fn stop_region_start(&self) -> f64 {
        self.entry() - self.stop_region_length
    }

    /// `s` of the road's start, m.
    pub fn start(&self) -> f64 {
        -self.half_length
    }

    /// `s` of the road's end (the ego's goal on the horizontal road), m.
    pub fn end(&self) -> f64 {
        self.half_length
    }

    /// Whether `s` lies in the stop region (closed interval).
    pub fn s_in_stop_region(&self, s: f64) -> bool {
        s >= self.stop_region_start() && s <= self.entry()
    }

    /// The intersection square.
    pub fn intersection(&self) -> Aabb {
        let h = self.intersection_half;
        Aabb {
            xmin: -h,
            xmax: h,
            ymin: -h,
            ymax: h,
        }
    }

    /// The surface of `route` (both lanes, the whole length).
    pub fn surface(&self, route: Route) -> Aabb {
        let (w, l) = (self.lane_width, self.half_length);
        match route {
            Route::Horizontal => Aabb {
                xmin: -l,
                xmax: l,
                ymin: -w,
                ymax: w,
            },
            Route::Vertical => Aabb {
                xmin: -w,
                xmax: w,
                ymin: -l,
                ymax: l,
            },
        }
    }

    /// The stop region of `route`'s approach.
    pub fn stop_region(&self, route: Route) -> Aabb {
        let (w, a, b) = (self.lane_width, self.stop_region_start(), self.entry());
        match route {
            Route::Horizontal => Aabb {
                xmin: a,
                xmax: b,
                ymin: -w,
                ymax: w,
            },
            Route::Vertical => Aabb {
                xmin: -w,
                xmax: w,
                ymin: -b,
                ymax: -a,
            },
        }
    }

    /// The geometry block of a trace header.
    pub fn trace_geometry(&self, scenario: &Scenario) -> Geometry {
        let l = self.half_length;
        Geometry {
            intersection: self.intersection().to_array(),
            stop_regions: if scenario.world.crossing_road_stops() {
                vec![
                    self.stop_region(Route::Horizontal).to_array(),
                    self.stop_region(Route::Vertical).to_array(),
                ]
            } else {
                vec![self.stop_region(Route::Horizontal).to_array()]
            },
            lane_width: self.lane_width,
            extent: [-l, l, -l, l],
            vehicle_length: scenario.vehicle.length,
            vehicle_width: scenario.vehicle.width,
        }
    }
}

/// `angle` wrapped into `(-π, π]`.
pub fn wrap_angle(angle: f64) -> f64 {
    use std::f64::consts::{PI, TAU};
    let a = angle.rem_euclid(TAU);
    if a > PI {
        a - TAU
    } else {
        a
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn road() -> Road {
        Road::new(&Scenario::default())
    }

    #[test]
    fn default_layout_matches_the_design() {
        let r = road();
        assert_eq!(r.intersection().to_array(), [-4.0, 4.0, -4.0, 4.0]);
        assert_eq!(
            r.stop_region(Route::Horizontal).to_array(),
            [-9.0, -4.0, -4.0, 4.0]
        );
        assert_eq!(
            r.stop_region(Route::Vertical).to_array(),
            [-4.0, 4.0, 4.0, 9.0]
        );
        assert_eq!(r.lane_centre(Lane::Left), 2.0);
        assert_eq!(r.lane_centre(Lane::Right), -2.0);
    }

    #[test]
    fn road_frames_round_trip_and_point_along_the_driving_direction() {
        for route in [Route::Horizontal, Route::Vertical] {
            let (x, y) = Road::from_road(route, 3.0, -1.5);
            assert_eq!(Road::to_road(route, x, y), (3.0, -1.5));
            // one metre along s moves one metre along the heading
            let (x0, y0) = Road::from_road(route, 0.0, 0.0);
            let (x1, y1) = Road::from_road(route, 1.0, 0.0);
            let h = Road::heading(route);
            assert!((x1 - x0 - h.cos()).abs() < 1e-12 && (y1 - y0 - h.sin()).abs() < 1e-12);
        }
        // the vertical road's left lane (driving down) is at x > 0
        assert_eq!(Road::from_road(Route::Vertical, 0.0, 2.0), (2.0, 0.0));
    }

    #[test]
    fn lanes_and_angles() {
        let r = road();
        assert_eq!(r.lane_of(1.0), Some(Lane::Left));
        assert_eq!(r.lane_of(-3.9), Some(Lane::Right));
        assert_eq!(r.lane_of(4.1), None);
        assert!((wrap_angle(3.0 * std::f64::consts::PI) - std::f64::consts::PI).abs() < 1e-12);
        assert!((wrap_angle(-0.5) + 0.5).abs() < 1e-12);
    }
}
