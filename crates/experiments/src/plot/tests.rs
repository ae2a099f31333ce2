//! The charts' tests: the curves and the metrics writer, the helpers' ticks and
//! title layout, the ablation's and Table 2's charts.

use wisemove_rl::metrics::{Metrics, TrainingEpisode};
use wisemove_worlds::render::{text_width, Frame, Rgb};

use super::curve::return_range;
use super::draw::{label, ticks, title_layout, SCALE, TICKS, WHITE};
use super::*;
use crate::evaluate::FailureClass;
use crate::reproduce::ablation::Ablation;
use crate::reproduce::Table2;

#[test]
fn ticks_are_round_and_cover_the_range() {
    assert_eq!(
        ticks(0.0, 100_000.0, 5),
        vec![0.0, 20_000.0, 40_000.0, 60_000.0, 80_000.0, 100_000.0]
    );
    assert_eq!(ticks(-1.3, 0.9, 5), vec![-1.0, -0.5, 0.0, 0.5]);
    assert_eq!(label(20_000.0), "20K");
    assert_eq!(label(-0.5), "-0.5");
    assert_eq!(label(2_500_000.0), "2.5M");
}

fn rec(i: usize, ret: f32) -> TrainingEpisode {
    TrainingEpisode {
        step: i * 10,
        episode: i,
        ret,
        length: 10,
        success: None,
        success_rate: None,
        value_loss: None,
        policy_loss: None,
        cost: None,
        lambda: None,
    }
}

#[test]
fn write_metrics_writes_the_records_and_a_curve_with_its_mean() {
    let metrics = Metrics {
        episodes: (0..30).map(|i| rec(i, i as f32 - 10.0)).collect(),
    };
    let tmp = tempfile::tempdir().unwrap();
    write_metrics(&metrics, tmp.path()).unwrap();
    assert!(tmp.path().join("metrics.csv").is_file());
    assert!(tmp.path().join("metrics.json").is_file());
    let png = std::fs::read(tmp.path().join(CURVE_FILE)).unwrap();
    assert_eq!(&png[1..4], b"PNG");
    let img = image::load_from_memory(&png).unwrap().to_rgb8();
    assert_eq!(img.dimensions(), (800, 480));
    assert!(
        img.pixels().any(|p| p.0 == MEAN_COLOUR),
        "the rolling mean is drawn"
    );
}

#[test]
fn the_return_axis_always_has_a_zero_tick() {
    for returns in [
        vec![9.0, 500.0],
        vec![-1600.0, -120.0],
        vec![-3.0, 4.0],
        vec![],
    ] {
        let eps: Vec<_> = returns
            .iter()
            .enumerate()
            .map(|(i, &r)| rec(i, r))
            .collect();
        let (lo, hi) = return_range(&eps);
        assert!(
            ticks(lo, hi, TICKS).contains(&0.0),
            "{returns:?}: {lo}..{hi}"
        );
    }
}

#[test]
fn the_title_fits_every_frame_width() {
    for title in [
        "RETURN: MEAN OF LAST 100 (BLUE); SUCCESS RATE (GREEN)",
        "RETURN: EPISODES (GREY), MEAN OF LAST 100 (BLUE)",
    ] {
        for width in [240, 400, 640, 800, 1200] {
            let (scale, lines) = title_layout(title, width, 78.0);
            for (x, line) in &lines {
                assert!(x + text_width(line, scale) <= width, "{title} at {width}");
            }
            assert_eq!(
                lines.iter().map(|(_, l)| l.len()).sum::<usize>() + lines.len() - 1,
                title.len()
            );
        }
    }
    // The default curve.png (800 px) keeps the large font, on one line.
    let (scale, lines) = title_layout(
        "RETURN: EPISODES (GREY), MEAN OF LAST 100 (BLUE)",
        800,
        78.0,
    );
    assert_eq!((scale, lines.len()), (SCALE, 1));
}

#[test]
fn a_constrained_run_gets_a_cost_curve_and_an_unconstrained_one_none() {
    let constrained: Vec<TrainingEpisode> = (0..150)
        .map(|i| TrainingEpisode {
            cost: Some((i % 4) as f32),
            lambda: Some(i as f32 * 0.01),
            ..rec(i, -(i as f32))
        })
        .collect();
    let f = cost_curve(&constrained, 400, 300);
    let has = |f: &Frame, c: Rgb| f.data.chunks_exact(3).any(|p| p == c);
    assert!(has(&f, COST_COLOUR) && has(&f, LAMBDA_COLOUR));
    let tmp = tempfile::tempdir().unwrap();
    let m = Metrics {
        episodes: constrained,
    };
    write_metrics(&m, tmp.path()).unwrap();
    assert!(tmp.path().join(COST_CURVE_FILE).is_file());
    let plain = Metrics {
        episodes: (0..20).map(|i| rec(i, 1.0)).collect(),
    };
    let other = tempfile::tempdir().unwrap();
    write_metrics(&plain, other.path()).unwrap();
    assert!(!other.path().join(COST_CURVE_FILE).exists());
}

#[test]
fn success_line_only_when_episodes_report_success() {
    let rec = |i: usize, rate: Option<f32>| TrainingEpisode {
        step: i * 10,
        episode: i,
        ret: i as f32,
        length: 10,
        success: rate.map(|r| r > 0.5),
        success_rate: rate,
        value_loss: None,
        policy_loss: None,
        cost: None,
        lambda: None,
    };
    let has = |f: &Frame, c: Rgb| f.data.chunks_exact(3).any(|p| p == c);
    let plain: Vec<_> = (0..50).map(|i| rec(i, None)).collect();
    let f = training_curve(&plain, 400, 300);
    assert!(has(&f, MEAN_COLOUR) && !has(&f, SUCCESS_COLOUR));
    let driving: Vec<_> = (0..50).map(|i| rec(i, Some(i as f32 / 50.0))).collect();
    let f = training_curve(&driving, 400, 300);
    assert!(has(&f, MEAN_COLOUR) && has(&f, SUCCESS_COLOUR));
    let empty = training_curve(&[], 400, 300);
    assert!(!has(&empty, MEAN_COLOUR));
}

fn ablation_fixture() -> Ablation {
    use crate::reproduce::ablation::{AblationVariant, MeanStdPct};
    use crate::reproduce::table2_cell;
    let props = ["keep_moving", "keep_distance", "stay_in_lane"];
    let mut variants = vec![("all".to_string(), props.to_vec())];
    for p in props {
        variants.push((
            format!("without {p}"),
            props.iter().copied().filter(|q| *q != p).collect(),
        ));
    }
    variants.push(("none".into(), Vec::new()));
    let variants = variants
        .into_iter()
        .enumerate()
        .map(|(i, (name, kept))| AblationVariant {
            name,
            trained_with: kept.iter().map(|p| p.to_string()).collect(),
            success: table2_cell(vec![60.0 + 5.0 * i as f64, 80.0, 90.0]),
            violations: props
                .iter()
                .enumerate()
                .map(|(j, p)| {
                    let mean = 2.0 + j as f64 + i as f64;
                    (p.to_string(), MeanStdPct { mean, std: 1.0 })
                })
                .collect(),
            failures: FailureClass::ALL
                .iter()
                .map(|&c| {
                    let mean = match c {
                        FailureClass::Waited => 5.0 + i as f64,
                        FailureClass::Collided => 3.0,
                        _ => 0.0,
                    };
                    (c, MeanStdPct { mean, std: 0.0 })
                })
                .collect(),
        })
        .collect();
    Ablation {
        option: "KeepLane".into(),
        variants,
        trials: 3,
        steps: 1000,
        episodes: 10,
        seed: 0,
        profile: wisemove_options::Profile::Verdict,
        wall_seconds: 0.0,
    }
}

#[test]
fn the_ablation_chart_is_a_png_with_every_variant_and_property() {
    let ablation = ablation_fixture();
    let frame = ablation_chart(&ablation);
    let png = png_bytes(&frame).unwrap();
    assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n");
    let img = image::load_from_memory(&png).unwrap().to_rgb8();
    // five variants of 200 px and the margins; the legend's rows (four with
    // the failure classes) push the panels down from their 720 px with one
    assert_eq!(img.width(), 1110);
    assert_eq!(img.height(), 720 + 3 * 24);
    let count = |c: Rgb| img.pixels().filter(|p| p.0 == c).count();
    assert!(count(SUCCESS_COLOUR) > 5 * 1000, "five success bars");
    for (j, c) in PROPERTY_COLOURS.iter().take(3).enumerate() {
        assert!(count(*c) > 500, "property {j}'s bars");
    }
    assert_eq!(count(PROPERTY_COLOURS[3]), 0, "only three properties");
    // the failures stacked beside each success bar; a class with no episode
    // only in the legend
    let legend = count(FAILURE_COLOURS[2]);
    assert!(legend > 0 && legend < 400, "{legend}");
    assert!(count(FAILURE_COLOURS[0]) > 5 * 300 + legend, "waited");
    assert!(count(FAILURE_COLOURS[1]) > 5 * 150 + legend, "collided");
    // a removed property is drawn hollow: `without keep_moving`'s first bar has
    // a white inside
    // (the second variant's first bar, against the same bar filled)
    let hollow = ablation_chart(&Ablation {
        variants: ablation.variants[..2].to_vec(),
        ..ablation.clone()
    });
    let filled = ablation_chart(&Ablation {
        variants: vec![ablation.variants[0].clone(), ablation.variants[0].clone()],
        ..ablation
    });
    let blue = |f: &Frame| {
        f.data
            .chunks_exact(3)
            .filter(|p| *p == PROPERTY_COLOURS[0])
            .count()
    };
    assert!(
        blue(&hollow) * 4 < blue(&filled) * 3,
        "the removed property is hollow"
    );
}

#[test]
fn the_table2_chart_draws_both_rows_and_the_papers_values() {
    use crate::reproduce::{table2_cell, Cells};
    let cells = Cells(vec![
        ("Stop".into(), table2_cell(vec![50.0, 100.0])),
        ("KeepLane".into(), table2_cell(vec![10.0])),
    ]);
    let table = Table2 {
        table: 2,
        with: cells.clone(),
        without: cells,
        steps: 10,
        episodes: 5,
        trials: 2,
        seed: 0,
        evaluation_seed: 0,
        profile: wisemove_options::Profile::Verdict,
        own_setup: false,
        wall_seconds: 0.0,
    };
    let f = table2_chart(&table);
    let has = |c: Rgb| f.data.chunks_exact(3).any(|p| p == c);
    assert!(has(WITH_COLOUR) && has(WITHOUT_COLOUR) && has(PAPER_COLOUR));
}

/// A one-option chart is narrow: its title and all three legend entries still
/// fit inside the frame, above the plot.
#[test]
fn a_one_option_table2_chart_keeps_its_title_and_legend_inside() {
    use crate::reproduce::{table2_cell, Cells};
    let cells = Cells(vec![("KeepLane".into(), table2_cell(vec![1.0, 2.0]))]);
    let table = Table2 {
        table: 2,
        with: cells.clone(),
        without: cells,
        steps: 100000,
        episodes: 100,
        trials: 10,
        seed: 0,
        evaluation_seed: 0,
        profile: wisemove_options::Profile::Verdict,
        own_setup: false,
        wall_seconds: 0.0,
    };
    let f = table2_chart(&table);
    // above the plot (it starts at y = 70) only the title and the legend are drawn
    let above = |c: Rgb| (0..66).any(|y| (0..f.width).any(|x| f.pixel(x, y) == Some(c)));
    for c in [WITHOUT_COLOUR, WITH_COLOUR, PAPER_COLOUR] {
        assert!(above(c), "legend colour {c:?} missing");
    }
    // nothing touches the right edge: no text runs off the frame
    let edge = f.width - 1;
    assert!((0..66).all(|y| f.pixel(edge, y) == Some(WHITE)));
}
