//! Drawing what the ego perceives, for a trace whose ego does not perceive
//! perfectly: the buildings that block its sight, its sensor's range, the true
//! vehicles it does not perceive (faint) and its perceived positions where they
//! differ from the true ones (outlines). Under perfect perception nothing here is
//! drawn, so such a trace renders exactly as before.

use super::body::{body_centre, body_corners};
use super::palette;
use super::raster::Frame;
use super::scene::Viewport;
use crate::perception::PerceptionParams;
use crate::trace::{OtherVehicle, PerceivedVehicle, StepLine, Trace, VehicleState};

/// Segments of the polygon drawn for the sensor-range circle.
const CIRCLE_SEGMENTS: usize = 180;
/// Width of a perceived vehicle's outline, m.
const OUTLINE_WIDTH_M: f64 = 0.3;
/// A perceived position this far from the true one (either axis, m) is drawn.
const POSITION_TOLERANCE_M: f64 = 0.05;
/// A perceived heading this far from the true one (rad) is drawn.
const HEADING_TOLERANCE: f64 = 0.02;

/// The trace's perception setting, as far as drawing needs it.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct Sight {
    params: PerceptionParams,
}

impl Sight {
    /// The perception of `trace`'s scenario (its header's `perception` block), or
    /// `None` when the trace shows perfect perception: a perfect block and no step
    /// with a perception record.
    pub(crate) fn of(trace: &Trace) -> Option<Sight> {
        let params = trace
            .header
            .scenario
            .get("perception")
            .and_then(|p| serde_json::from_value::<PerceptionParams>(p.clone()).ok())
            .unwrap_or_default();
        let recorded = trace.steps.iter().any(|s| s.perception.is_some());
        (recorded || !params.is_perfect()).then_some(Sight { params })
    }

    /// The occluders, filled in building grey (part of the static background).
    pub(crate) fn draw_buildings(&self, frame: &mut Frame, vp: &Viewport) {
        for b in self.occluder_boxes() {
            vp.fill_box(frame, b, palette::BUILDING);
        }
    }

    /// The outline of the sensor's range around the ego of `step`, when the range
    /// is limited.
    pub(crate) fn draw_range(
        &self,
        frame: &mut Frame,
        vp: &Viewport,
        ego: &VehicleState,
        wheelbase: f64,
        width_m: f64,
    ) {
        let Some(range) = self.params.range else {
            return;
        };
        let (cx, cy) = self.sensor(ego, wheelbase);
        let point = |k: usize| {
            let a = k as f64 * std::f64::consts::TAU / CIRCLE_SEGMENTS as f64;
            (cx + range * a.cos(), cy + range * a.sin())
        };
        for k in 0..CIRCLE_SEGMENTS {
            vp.line(
                frame,
                point(k),
                point(k + 1),
                width_m,
                palette::SENSOR_RANGE,
            );
        }
    }

    /// The occluders as boxes `[xmin, xmax, ymin, ymax]`.
    pub(crate) fn occluder_boxes(&self) -> Vec<[f64; 4]> {
        self.params
            .occluders
            .iter()
            .map(|o| o.aabb().to_array())
            .collect()
    }

    /// The sensor's range, m (`None`: unlimited).
    pub(crate) fn range(&self) -> Option<f64> {
        self.params.range
    }

    /// Where the sensor of an ego in `ego` is: `sensor_ahead` ahead of its body's
    /// centre along its heading.
    pub(crate) fn sensor(&self, ego: &VehicleState, wheelbase: f64) -> (f64, f64) {
        let (sin, cos) = ego.theta.sin_cos();
        self.params
            .sensor_from(body_centre(ego, wheelbase), (cos, sin))
    }
}

/// Whether the ego of `step` does not perceive the true vehicle `other`.
pub(crate) fn unperceived(step: &StepLine, other: &OtherVehicle) -> bool {
    step.perception
        .as_ref()
        .is_some_and(|p| p.unperceived.contains(&other.id))
}

/// The perceived vehicles of `step` drawn as outlines: those coasting from
/// memory, those with no true vehicle, and those measured away from the truth.
pub(crate) fn outlined(step: &StepLine) -> impl Iterator<Item = &PerceivedVehicle> {
    step.perception
        .iter()
        .flat_map(|p| &p.perceived)
        .filter(|p| !p.detected || differs(p, step.vehicles.iter().find(|v| v.id == p.id)))
}

/// Whether a perceived position is visibly off its true vehicle's (or has none).
fn differs(p: &PerceivedVehicle, truth: Option<&OtherVehicle>) -> bool {
    truth.is_none_or(|t| {
        (p.x - t.state.x).abs() > POSITION_TOLERANCE_M
            || (p.y - t.state.y).abs() > POSITION_TOLERANCE_M
            || (p.theta - t.state.theta).abs() > HEADING_TOLERANCE
    })
}

/// Draws the outline of a perceived vehicle's body (cyan when detected on this
/// step, magenta when coasting).
pub(crate) fn draw_outline(frame: &mut Frame, vp: &Viewport, trace: &Trace, p: &PerceivedVehicle) {
    let h = &trace.header;
    let c = body_corners(&p.state(), &h.geometry, h.wheelbase);
    let colour = if p.detected {
        palette::PERCEIVED
    } else {
        palette::COASTING
    };
    for k in 0..4 {
        vp.line(frame, c[k], c[(k + 1) % 4], OUTLINE_WIDTH_M, colour);
    }
}
