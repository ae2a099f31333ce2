//! The self-contained HTML replay page: one file with inline CSS and JavaScript
//! drawing on a canvas, the trace embedded as JSON; it loads nothing from anywhere.

use std::collections::BTreeMap;
use std::io::Write;
use std::path::Path;

use serde::Serialize;

use super::body::body_corners;
use super::output::write_atomically;
use super::palette;
use super::scene::check_trace;
use super::sight::{self, Sight};
use super::{RenderError, RenderOptions};
use crate::trace::{Header, OutcomeLine, StepLine, Trace, VehicleState};

/// The page; `/*TRACE_DATA*/` is replaced by the [`PageData`] JSON.
const TEMPLATE: &str = include_str!("page.html");
/// The placeholder in [`TEMPLATE`].
const PLACEHOLDER: &str = "/*TRACE_DATA*/";
/// Body corners are embedded rounded to this many steps per metre (1 cm).
const CORNER_RESOLUTION: f64 = 100.0;

/// What the page's script reads.
#[derive(Serialize)]
struct PageData<'a> {
    header: &'a Header,
    step_count: usize,
    steps: &'a [StepLine],
    outcome: Option<&'a OutcomeLine>,
    /// Per step: the ego's body corners, then each other vehicle's, in list order,
    /// from [`body_corners`] so the page places bodies exactly like the frames.
    bodies: Vec<Vec<[[f64; 2]; 4]>>,
    colours: BTreeMap<&'static str, String>,
    style: Style,
    /// What the ego perceived, only for a trace with imperfect perception.
    #[serde(skip_serializing_if = "Option::is_none")]
    perception: Option<PerceptionPage>,
}

/// The perception drawing of the page: the buildings, and per step the sensor
/// and the perceived positions drawn as outlines (see `sight`).
#[derive(Serialize)]
struct PerceptionPage {
    /// The occluders, `[xmin, xmax, ymin, ymax]`.
    occluders: Vec<[f64; 4]>,
    /// The sensor's range, m (`None`: unlimited, no circle).
    range: Option<f64>,
    /// Per step, the sensor's position.
    sensors: Vec<[f64; 2]>,
    /// Per step, the outlined perceived vehicles.
    outlines: Vec<Vec<Outline>>,
}

/// One perceived vehicle drawn as an outline.
#[derive(Serialize)]
struct Outline {
    /// Its body's corners, in [`body_corners`]' order.
    body: [[f64; 2]; 4],
    /// Whether it was detected on the step (false: coasting).
    detected: bool,
}

/// The drawing constants the page shares with the frames (the defaults of
/// [`RenderOptions`]).
#[derive(Serialize)]
struct Style {
    margin_m: f64,
    marking_width_m: f64,
    dash_length_m: f64,
    dash_gap_m: f64,
    stop_line_width_m: f64,
    stopped_speed: f64,
    front_fraction: f64,
}

/// Writes one self-contained HTML page that replays the trace: play/pause, a step
/// slider, playback speed, and per step the step number and time, the ego's state
/// and action, the true atomic propositions, the rule verdicts, the active option,
/// the planner's decision and the episode outcome; under imperfect perception also
/// the buildings, the sensor range, the vehicles not perceived (faint), the
/// perceived positions that differ (outlines) and per step what was perceived.
/// No external script, style sheet,
/// font or image is referenced.
pub fn write_html(trace: &Trace, path: &Path) -> Result<(), RenderError> {
    check_trace(trace)?;
    let page = html_page(trace).map_err(|error| RenderError::Json {
        path: path.to_path_buf(),
        error,
    })?;
    write_atomically(path, |out| {
        out.write_all(page.as_bytes())
            .map_err(|error| RenderError::Io {
                path: path.to_path_buf(),
                error,
            })
    })
}

/// The page's text.
fn html_page(trace: &Trace) -> Result<String, serde_json::Error> {
    let opts = RenderOptions::default();
    let h = &trace.header;
    let corners = |s| body_corners(s, &h.geometry, h.wheelbase).map(|(x, y)| [round(x), round(y)]);
    let bodies = trace
        .steps
        .iter()
        .map(|step| {
            std::iter::once(corners(&step.ego))
                .chain(step.vehicles.iter().map(|v| corners(&v.state)))
                .collect()
        })
        .collect();
    let perception = Sight::of(trace).map(|sight| perception_page(trace, &sight));
    let mut colours: BTreeMap<&'static str, String> = [
        ("grass", palette::GRASS),
        ("road", palette::ROAD),
        ("intersection", palette::INTERSECTION),
        ("marking", palette::MARKING),
        ("stop_region", palette::STOP_REGION),
        ("stop_line", palette::STOP_LINE),
        ("ego", palette::EGO),
        ("ego_front", palette::EGO_FRONT),
        ("other", palette::OTHER),
        ("other_front", palette::OTHER_FRONT),
        ("other_stopped", palette::OTHER_STOPPED),
        ("other_stopped_front", palette::OTHER_STOPPED_FRONT),
        ("bar", palette::BAR),
    ]
    .into_iter()
    .map(|(name, c)| (name, palette::css(c)))
    .collect();
    if perception.is_some() {
        colours.extend(perception_colours());
    }
    let data = PageData {
        header: h,
        step_count: trace.steps.len(),
        steps: &trace.steps,
        outcome: trace.outcome.as_ref(),
        bodies,
        colours,
        style: Style {
            margin_m: opts.margin_m,
            marking_width_m: opts.marking_width_m,
            dash_length_m: opts.dash_length_m,
            dash_gap_m: opts.dash_gap_m,
            stop_line_width_m: opts.stop_line_width_m,
            stopped_speed: opts.stopped_speed,
            front_fraction: opts.front_fraction,
        },
        perception,
    };
    let json = script_safe(&serde_json::to_string(&data)?);
    Ok(TEMPLATE.replacen(PLACEHOLDER, &json, 1))
}

/// The page's perception drawing of `trace`, whose perception is `sight`.
fn perception_page(trace: &Trace, sight: &Sight) -> PerceptionPage {
    let h = &trace.header;
    let corners = |s: &VehicleState| {
        body_corners(s, &h.geometry, h.wheelbase).map(|(x, y)| [round(x), round(y)])
    };
    let outlines = trace
        .steps
        .iter()
        .map(|step| {
            sight::outlined(step)
                .map(|p| Outline {
                    body: corners(&p.state()),
                    detected: p.detected,
                })
                .collect()
        })
        .collect();
    let sensors = trace
        .steps
        .iter()
        .map(|step| {
            let (x, y) = sight.sensor(&step.ego, h.wheelbase);
            [round(x), round(y)]
        })
        .collect();
    PerceptionPage {
        occluders: sight.occluder_boxes(),
        range: sight.range(),
        sensors,
        outlines,
    }
}

/// The perception colours by the names the page's script reads.
fn perception_colours() -> impl Iterator<Item = (&'static str, String)> {
    [
        ("building", palette::BUILDING),
        ("sensor_range", palette::SENSOR_RANGE),
        ("unseen", palette::UNSEEN),
        ("unseen_front", palette::UNSEEN_FRONT),
        ("perceived", palette::PERCEIVED),
        ("coasting", palette::COASTING),
    ]
    .into_iter()
    .map(|(name, c)| (name, palette::css(c)))
}

/// `v` rounded to [`CORNER_RESOLUTION`].
fn round(v: f64) -> f64 {
    (v * CORNER_RESOLUTION).round() / CORNER_RESOLUTION
}

/// JSON that can sit inside a `<script>` element: `<`, `>` and `&` (which JSON only
/// allows inside strings) become `\u` escapes, so no string in the trace can close
/// the element or start markup.
fn script_safe(json: &str) -> String {
    let mut out = String::with_capacity(json.len());
    for c in json.chars() {
        match c {
            '<' => out.push_str("\\u003c"),
            '>' => out.push_str("\\u003e"),
            '&' => out.push_str("\\u0026"),
            '\u{2028}' => out.push_str("\\u2028"),
            '\u{2029}' => out.push_str("\\u2029"),
            c => out.push(c),
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn script_safe_json_still_parses_to_the_same_value() {
        let value = serde_json::json!({"reason": "</script><b>&amp;\u{2028}"});
        let safe = script_safe(&value.to_string());
        assert!(!safe.contains('<') && !safe.contains('>') && !safe.contains('&'));
        let back: serde_json::Value = serde_json::from_str(&safe).unwrap();
        assert_eq!(back, value);
    }

    #[test]
    fn the_page_follows_the_fragment_zooms_and_has_a_timeline() {
        // Behaviour of the script, pinned by its hooks (the page itself is checked
        // by eye in a browser; see the README).
        for hook in [
            "addEventListener(\"hashchange\"",
            "id=\"follow\"",
            "FOLLOW_SPAN_M",
            "id=\"timeline\"",
            "function drawTimeline()",
            "ruleNames.forEach",
            "width >= 760",
        ] {
            assert!(TEMPLATE.contains(hook), "{hook}");
        }
    }

    #[test]
    fn template_has_one_placeholder() {
        assert_eq!(TEMPLATE.matches(PLACEHOLDER).count(), 1);
    }
}
