//! Rendering of a small hand-built trace: what the pixels, the GIF and the HTML page
//! must contain.

use std::collections::BTreeMap;
use std::f64::consts::FRAC_PI_2;
use std::fs;

use wisemove_verifier::Verdict;
use wisemove_worlds::render::{
    body_centre, palette, render_frame, write_gif, write_html, write_png_frames, Frame,
    RenderError, RenderOptions, Rgb, Viewport,
};
use wisemove_worlds::trace::{
    Action, Geometry, Header, OtherVehicle, OutcomeLine, StepLine, Trace, VehicleState,
};

const WHEELBASE: f64 = 1.7;

fn geometry() -> Geometry {
    Geometry {
        intersection: [-4.0, 4.0, -4.0, 4.0],
        stop_regions: vec![[-9.0, -4.0, -4.0, 4.0], [-4.0, 4.0, 4.0, 9.0]],
        lane_width: 4.0,
        extent: [-50.0, 50.0, -50.0, 50.0],
        vehicle_length: 2.5,
        vehicle_width: 1.7,
    }
}

fn state(x: f64, y: f64, theta: f64, v: f64) -> VehicleState {
    VehicleState {
        x,
        y,
        theta,
        v,
        psi: 0.0,
    }
}

/// Five steps: the ego drives right on the horizontal road's lower lane; vehicle 1
/// waits (v = 0) heading down on the vertical road, vehicle 2 drives right ahead.
fn trace() -> Trace {
    let steps = (0..5u64)
        .map(|k| {
            let t = k as f64 * 0.1;
            let mut aps = BTreeMap::new();
            aps.insert("on_route".to_string(), true);
            aps.insert("in_stop_region".to_string(), false);
            let mut verdicts = BTreeMap::new();
            verdicts.insert("stop_in_stop_region".to_string(), Verdict::Undecided);
            StepLine {
                step: k,
                ego: state(-20.0 + 5.0 * t, -2.0, 0.0, 5.0),
                action: Action {
                    acc: 0.0,
                    psi_dot: 0.0,
                },
                vehicles: vec![
                    OtherVehicle {
                        id: 1,
                        state: state(2.0, 20.0, -FRAC_PI_2, 0.0),
                    },
                    OtherVehicle {
                        id: 2,
                        state: state(10.0 + 8.0 * t, 2.0, 0.0, 8.0),
                    },
                ],
                aps,
                verdicts,
                option: Some("keep_lane".to_string()),
                decision: None,
                shield_brake: false,
                perception: None,
            }
        })
        .collect();
    Trace {
        header: Header {
            seed: 7,
            dt: 0.1,
            wheelbase: WHEELBASE,
            aps: vec!["on_route".into(), "in_stop_region".into()],
            geometry: geometry(),
            scenario: serde_json::json!({"note": "hand-built </script> test"}),
        },
        steps,
        outcome: Some(OutcomeLine {
            outcome: wisemove_worlds::OutcomeKind::Success,
            steps: 5,
            reason: "reached the goal".into(),
        }),
    }
}

/// The colour of the pixel containing the world point `(x, y)`.
fn at(frame: &Frame, x: f64, y: f64) -> Rgb {
    let vp = Viewport::new(&geometry(), &RenderOptions::default()).unwrap();
    let (px, py) = vp.to_pixel(x, y);
    frame.pixel(px.floor() as u32, py.floor() as u32).unwrap()
}

#[test]
fn ego_body_centre_has_the_ego_colour_on_every_step() {
    let trace = trace();
    let opts = RenderOptions::default();
    for (k, step) in trace.steps.iter().enumerate() {
        let frame = render_frame(&trace, k, &opts).unwrap();
        let (cx, cy) = body_centre(&step.ego, WHEELBASE);
        assert_eq!(at(&frame, cx, cy), palette::EGO, "step {k}");
        // The front part (heading +x) is lighter, the rear overhang is body colour.
        assert_eq!(at(&frame, cx + 1.1, cy), palette::EGO_FRONT, "step {k}");
        assert_eq!(at(&frame, cx - 1.1, cy), palette::EGO, "step {k}");
        // Where the ego was on step 0 is road again on step 4.
        if k == 4 {
            assert_eq!(at(&frame, -20.0, -2.0), palette::ROAD);
        }
    }
}

#[test]
fn roads_grass_stop_regions_and_intersection_have_their_colours() {
    let frame = render_frame(&trace(), 0, &RenderOptions::default()).unwrap();
    assert_eq!(at(&frame, -35.0, -2.0), palette::ROAD, "horizontal road");
    assert_eq!(at(&frame, 2.0, -30.0), palette::ROAD, "vertical road");
    assert_eq!(at(&frame, -30.0, 30.0), palette::GRASS);
    assert_eq!(at(&frame, 30.0, -30.0), palette::GRASS);
    assert_eq!(at(&frame, 0.0, 0.0), palette::INTERSECTION);
    assert_eq!(at(&frame, -7.0, -2.0), palette::STOP_REGION);
    assert_eq!(at(&frame, -2.0, 7.0), palette::STOP_REGION);
    assert_eq!(
        at(&frame, -4.2, 2.0),
        palette::STOP_LINE,
        "stop line at the box"
    );
    assert_eq!(
        at(&frame, -3.9, 2.0),
        palette::INTERSECTION,
        "line stays outside it"
    );
    assert_eq!(
        at(&frame, -2.0, 4.2),
        palette::STOP_LINE,
        "vertical approach's line"
    );
    assert_eq!(at(&frame, -40.0, 4.0), palette::MARKING, "edge line");
    assert_eq!(
        at(&frame, -5.0, 0.0),
        palette::MARKING,
        "first dash of the divider"
    );
    assert_eq!(
        at(&frame, -7.0, 0.0),
        palette::STOP_REGION,
        "gap between dashes"
    );
}

#[test]
fn a_vehicle_heading_down_covers_pixels_along_y_not_x() {
    let frame = render_frame(&trace(), 0, &RenderOptions::default()).unwrap();
    // Vehicle 1: rear axle (2, 20), heading -y; body x 1.15..2.85, y 17.9..20.4.
    assert_eq!(
        at(&frame, 2.0, 20.25),
        palette::OTHER_STOPPED,
        "rear overhang"
    );
    assert_eq!(
        at(&frame, 2.0, 18.05),
        palette::OTHER_STOPPED_FRONT,
        "front is down"
    );
    assert_eq!(at(&frame, 2.0, 20.6), palette::ROAD, "behind the body");
    assert_eq!(at(&frame, 2.0, 17.7), palette::ROAD, "ahead of the body");
    assert_eq!(
        at(&frame, 3.05, 19.9),
        palette::ROAD,
        "right of the narrow body"
    );
    assert_eq!(
        at(&frame, 0.95, 19.9),
        palette::ROAD,
        "left of the narrow body"
    );
    // Vehicle 2 is moving, so it has the moving colour.
    let c = body_centre(&trace().steps[0].vehicles[1].state, WHEELBASE);
    assert_eq!(at(&frame, c.0 - 1.0, c.1 + 0.7), palette::OTHER);
}

#[test]
fn every_pixel_is_a_palette_colour_and_the_outcome_shows_on_the_last_frame_only() {
    let trace = trace();
    let opts = RenderOptions::default();
    let vp = Viewport::new(&geometry(), &opts).unwrap();
    let bar_pixels = |frame: &Frame, colour: Rgb| {
        frame.data[..(vp.bar_height() * frame.width * 3) as usize]
            .chunks_exact(3)
            .filter(|p| *p == colour)
            .count()
    };
    let first = render_frame(&trace, 0, &opts).unwrap();
    let last = render_frame(&trace, 4, &opts).unwrap();
    for frame in [&first, &last] {
        assert!(frame
            .data
            .chunks_exact(3)
            .all(|p| palette::PALETTE.contains(&[p[0], p[1], p[2]])));
        assert!(bar_pixels(frame, palette::TEXT) > 100, "step text is drawn");
    }
    assert_eq!(bar_pixels(&first, palette::SUCCESS), 0);
    assert!(
        bar_pixels(&last, palette::SUCCESS) > 100,
        "outcome text on the last frame"
    );
    assert_ne!(first, last);
}

#[test]
fn gif_decodes_to_the_drawn_frames_with_dt_delays() {
    let dir = tempfile::tempdir().unwrap();
    let trace = trace();
    let vp = Viewport::new(&geometry(), &RenderOptions::default()).unwrap();
    for (stride, frames) in [(1, 5), (2, 3), (3, 3), (10, 2)] {
        let path = dir.path().join(format!("s{stride}.gif"));
        let opts = RenderOptions {
            frame_stride: stride,
            ..RenderOptions::default()
        };
        write_gif(&trace, &path, &opts).unwrap();
        let mut options = gif::DecodeOptions::new();
        options.set_color_output(gif::ColorOutput::Indexed);
        let mut decoder = options.read_info(fs::File::open(&path).unwrap()).unwrap();
        assert_eq!(
            (decoder.width() as u32, decoder.height() as u32),
            (vp.width, vp.height)
        );
        // Composite the frames (each paints its rectangle over the previous picture).
        let mut canvas = vec![0u8; (vp.width * vp.height) as usize];
        let mut delays = Vec::new();
        while let Some(frame) = decoder.read_next_frame().unwrap() {
            delays.push(frame.delay);
            assert_eq!(frame.dispose, gif::DisposalMethod::Keep);
            let (left, top, fw) = (
                frame.left as usize,
                frame.top as usize,
                frame.width as usize,
            );
            for (r, row) in frame.buffer.chunks_exact(fw).enumerate() {
                let start = (top + r) * vp.width as usize + left;
                canvas[start..start + fw].copy_from_slice(row);
            }
            if delays.len() == 1 {
                assert_eq!(
                    (frame.width as u32, frame.height as u32),
                    (vp.width, vp.height)
                );
                assert_eq!(canvas, indexed(&render_frame(&trace, 0, &opts).unwrap()));
            }
        }
        assert_eq!(delays.len(), frames, "stride {stride}");
        assert_eq!(
            delays[0],
            (stride.min(4) * 10) as u16,
            "stride {stride}: dt x stride"
        );
        assert_eq!(*delays.last().unwrap(), 200, "final hold");
        // The composited picture is the last step's frame, pixel for pixel.
        assert_eq!(canvas, indexed(&render_frame(&trace, 4, &opts).unwrap()));
    }
}

/// A frame's pixels as palette indices.
fn indexed(frame: &Frame) -> Vec<u8> {
    frame
        .data
        .chunks_exact(3)
        .map(|p| palette::index_of([p[0], p[1], p[2]]))
        .collect()
}

#[test]
fn png_frames_follow_the_stride_and_decode_to_the_rendered_frames() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("frames");
    let trace = trace();
    let opts = RenderOptions {
        frame_stride: 2,
        ..RenderOptions::default()
    };
    let written = write_png_frames(&trace, &out, &opts).unwrap();
    let names: Vec<String> = written
        .iter()
        .map(|p| p.file_name().unwrap().to_string_lossy().into_owned())
        .collect();
    assert_eq!(
        names,
        ["step_00000.png", "step_00002.png", "step_00004.png"]
    );
    let mut listed: Vec<_> = fs::read_dir(&out)
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    listed.sort();
    assert_eq!(listed.len(), 3, "no temporary files left: {listed:?}");
    let decoded = image::open(&written[1]).unwrap().to_rgb8();
    let frame = render_frame(&trace, 2, &opts).unwrap();
    assert_eq!(
        (decoded.width(), decoded.height()),
        (frame.width, frame.height)
    );
    assert_eq!(decoded.into_raw(), frame.data);
}

#[test]
fn html_page_is_self_contained_and_embeds_the_trace() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("replay.html");
    let trace = trace();
    write_html(&trace, &path).unwrap();
    let page = fs::read_to_string(&path).unwrap();
    assert!(!page.contains("http://") && !page.contains("https://"));
    for reference in [
        "src=",
        "href=",
        "<link",
        "@import",
        "url(",
        "fetch(",
        "XMLHttpRequest",
    ] {
        assert!(!page.contains(reference), "page references {reference}");
    }
    assert!(page.contains("\"step_count\":5"));
    // The scenario's "</script>" is escaped: only the page's own two scripts close.
    assert_eq!(page.matches("</script>").count(), 2);
    let start = page.find("application/json\">").unwrap() + "application/json\">".len();
    let end = start + page[start..].find("</script>").unwrap();
    let data: serde_json::Value = serde_json::from_str(&page[start..end]).unwrap();
    assert_eq!(data["steps"].as_array().unwrap().len(), 5);
    assert_eq!(
        data["bodies"][0].as_array().unwrap().len(),
        3,
        "ego and two others"
    );
    assert_eq!(data["outcome"]["outcome"], "success");
    assert_eq!(
        data["header"]["scenario"]["note"],
        "hand-built </script> test"
    );
    for control in [
        "id=\"play\"",
        "id=\"slider\"",
        "id=\"speed\"",
        "id=\"verdicts\"",
        "id=\"aps\"",
    ] {
        assert!(page.contains(control), "missing {control}");
    }
}

#[test]
fn bad_input_is_an_error_and_leaves_no_file() {
    let dir = tempfile::tempdir().unwrap();
    let mut empty = trace();
    empty.steps.clear();
    let gif = dir.path().join("x.gif");
    let html = dir.path().join("x.html");
    let opts = RenderOptions::default();
    assert!(matches!(
        write_gif(&empty, &gif, &opts),
        Err(RenderError::EmptyTrace)
    ));
    assert!(matches!(
        write_html(&empty, &html),
        Err(RenderError::EmptyTrace)
    ));
    assert!(matches!(
        render_frame(&trace(), 5, &opts),
        Err(RenderError::StepOutOfRange { index: 5, len: 5 })
    ));
    let zero = RenderOptions {
        pixels_per_metre: 0.0,
        ..RenderOptions::default()
    };
    let err = write_gif(&trace(), &gif, &zero).unwrap_err();
    assert!(err.to_string().contains("pixels_per_metre"), "{err}");
    let huge = RenderOptions {
        pixels_per_metre: 1000.0,
        ..RenderOptions::default()
    };
    assert!(matches!(
        render_frame(&trace(), 0, &huge),
        Err(RenderError::FrameTooLarge { .. })
    ));
    let mut bad = trace();
    bad.header.geometry.extent = [5.0, -5.0, 0.0, 1.0];
    let err = render_frame(&bad, 0, &opts).unwrap_err();
    assert!(err.to_string().contains("extent"), "{err}");
    let missing = dir.path().join("no/such/dir/x.gif");
    let err = write_gif(&trace(), &missing, &opts).unwrap_err();
    assert!(
        matches!(&err, RenderError::Io { path, .. } if *path == missing),
        "{err}"
    );
    assert_eq!(
        fs::read_dir(dir.path()).unwrap().count(),
        0,
        "nothing written"
    );
}
