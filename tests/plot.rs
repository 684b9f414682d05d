//! The four-panel SVG figure: every series, label and error bar is in the document.

#![cfg(feature = "plot")]

use granular_rheology::plot::{Figure, Marker, Panel, Series};

fn demo() -> Figure {
    let theory: Vec<(f64, f64, f64)> = (1..=10)
        .map(|m| (m as f64, (m as f64).sqrt(), 0.0))
        .collect();
    let esmc: Vec<(f64, f64, f64)> = (1..=10)
        .step_by(3)
        .map(|m| (m as f64, (m as f64).sqrt() * 1.02, 0.05))
        .collect();
    let panel = |name: &str| Panel {
        y_label: name.to_string(),
        series: vec![
            Series {
                label: "Grad theory".into(),
                marker: Marker::Line,
                points: theory.clone(),
            },
            Series {
                label: "ESMC".into(),
                marker: Marker::Circle,
                points: esmc.clone(),
            },
            Series {
                label: "MD".into(),
                marker: Marker::Triangle,
                points: esmc.iter().map(|p| (p.0, p.1 * 0.97, 0.08)).collect(),
            },
        ],
    };
    Figure {
        title: "Fig. 1: phi = 0.05, alpha = 0.9".into(),
        x_label: "m1/m2".into(),
        panels: [panel("Pi"), panel("mu"), panel("theta"), panel("T1/T2")],
    }
}

#[test]
fn figure_has_every_panel_series_and_label() {
    let svg = demo().to_svg(1000, 800).unwrap();
    assert!(svg.starts_with("<svg") && svg.trim_end().ends_with("</svg>"));
    for text in [
        "Fig. 1: phi = 0.05, alpha = 0.9",
        "m1/m2",
        "Pi",
        "mu",
        "theta",
        "T1/T2",
        "Grad theory",
        "ESMC",
        "MD",
    ] {
        assert!(svg.contains(text), "missing {text}");
    }
    // 4 panels × 4 ESMC circles of radius 5, plus one legend circle per panel (error bars
    // add their own small centre circles).
    assert_eq!(svg.matches("r=\"5\"").count(), 4 * 4 + 4);
    // Each panel has one theory polyline and the legend line.
    assert!(svg.matches("<polyline").count() >= 4);
}

#[test]
fn empty_and_degenerate_panels_still_render() {
    let mut figure = demo();
    figure.panels[0].series.clear();
    figure.panels[1].series[0].points = vec![(1.0, 2.0, 0.0)];
    figure.panels[2].series[1].points[0].1 = f64::NAN;
    let svg = figure.to_svg(800, 600).unwrap();
    assert!(svg.contains("</svg>"));
}

#[test]
#[ignore = "writes target/plot-demo.svg for a look"]
fn write_demo() {
    std::fs::write("target/plot-demo.svg", demo().to_svg(1000, 800).unwrap()).unwrap();
}
