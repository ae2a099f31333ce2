//! Traces and frames under imperfect perception: a trace records the vehicles the
//! ego does not perceive (one hidden behind a building is listed), a trace under
//! perfect perception has none of the perception fields, and only a frame of a
//! trace with perception shows its colours.

use wisemove_worlds::episode::{record_episode, EgoDriverKind};
use wisemove_worlds::render::{body_centre, body_corners, palette, render_frame, RenderOptions};
use wisemove_worlds::trace::{StepLine, Trace};
use wisemove_worlds::{Scenario, World};

/// The occluded stress scenario: four corner buildings, a 60 m range.
fn occluded() -> Scenario {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../configs/stress/occluded.json"
    );
    Scenario::from_json(&std::fs::read_to_string(path).unwrap()).unwrap()
}

fn trace_of(scenario: Scenario, seed: u64) -> Trace {
    let mut world = World::new(scenario).unwrap();
    record_episode(&mut world, EgoDriverKind::Programmed, seed).unwrap()
}

/// Whether true vehicle `id` of `step` is within the sensor's range but every
/// point of its body (centre and corners) is behind one of the buildings.
fn hidden_by_a_building(trace: &Trace, step: &StepLine, id: u32, sc: &Scenario) -> bool {
    let h = &trace.header;
    let p = &sc.perception;
    assert_eq!(
        p.sensor_ahead, 0.0,
        "the sensor is at the ego body's centre"
    );
    let sensor = body_centre(&step.ego, h.wheelbase);
    let other = step.vehicles.iter().find(|v| v.id == id).unwrap();
    let mut points = body_corners(&other.state, &h.geometry, h.wheelbase).to_vec();
    points.push(body_centre(&other.state, h.wheelbase));
    let range = p.range.unwrap();
    points.iter().all(|&q| {
        let near = (q.0 - sensor.0).hypot(q.1 - sensor.1) <= range;
        near && p.occluders.iter().any(|o| o.blocks(sensor, q))
    })
}

#[test]
fn an_occluded_trace_lists_a_vehicle_hidden_behind_a_building_as_not_perceived() {
    let sc = occluded();
    let trace = trace_of(sc.clone(), 3);
    assert!(trace.steps.iter().all(|s| s.perception.is_some()));
    let hidden = trace.steps.iter().find_map(|s| {
        let record = s.perception.as_ref().unwrap();
        let id = *record
            .unperceived
            .iter()
            .find(|&&id| hidden_by_a_building(&trace, s, id, &sc))?;
        Some((s.step, id, record.clone()))
    });
    let (step, id, record) = hidden.expect("some step hides a vehicle behind a building");
    assert!(
        record.perceived.iter().all(|p| p.id != id),
        "step {step}: vehicle {id} is listed as not perceived, so not in the perceived list"
    );
    // The header carries the perception block the trace was recorded with.
    let block = &trace.header.scenario["perception"];
    assert_eq!(block["range"], 60.0);
    assert_eq!(block["occluders"].as_array().unwrap().len(), 4);
}

#[test]
fn a_coasting_track_is_recorded_as_not_detected() {
    let trace = trace_of(occluded(), 3);
    let coasting = trace.steps.iter().any(|s| {
        let record = s.perception.as_ref().unwrap();
        record.perceived.iter().any(|p| !p.detected)
    });
    assert!(coasting, "some track coasts from memory in seed 3");
}

#[test]
fn a_perfect_perception_trace_has_no_perception_fields() {
    let trace = trace_of(Scenario::default(), 3);
    let mut text = Vec::new();
    trace.write_jsonl(&mut text).unwrap();
    let text = String::from_utf8(text).unwrap();
    assert!(trace.steps.iter().all(|s| s.perception.is_none()));
    for needle in [
        "\"perception\"",
        "\"perceived\"",
        "\"unperceived\"",
        "\"detected\"",
    ] {
        assert!(
            !text.contains(needle),
            "{needle} in a perfect-perception trace"
        );
    }
    let back = Trace::read_jsonl(text.as_bytes()).unwrap();
    assert!(back.steps.iter().all(|s| s.perception.is_none()));
}

/// Whether any pixel of step `index`'s frame has one of the perception colours.
fn shows_perception(trace: &Trace, index: usize) -> bool {
    let frame = render_frame(trace, index, &RenderOptions::default()).unwrap();
    frame
        .data
        .chunks_exact(3)
        .any(|px| palette::PERCEPTION_COLOURS.contains(&[px[0], px[1], px[2]]))
}

#[test]
fn only_a_trace_with_perception_draws_buildings_and_sight() {
    let perfect = trace_of(Scenario::default(), 3);
    assert!(!shows_perception(&perfect, 0));
    let occluded = trace_of(occluded(), 3);
    assert!(shows_perception(&occluded, 0));
    let frame = render_frame(&occluded, 0, &RenderOptions::default()).unwrap();
    let has = |colour| {
        frame
            .data
            .chunks_exact(3)
            .any(|px| [px[0], px[1], px[2]] == colour)
    };
    assert!(has(palette::BUILDING) && has(palette::SENSOR_RANGE));
    assert!(has(palette::UNSEEN), "seed 3 starts with hidden vehicles");
}
