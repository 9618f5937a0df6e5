//! Placeholder main; the experiments are added with the orchestrator.
#![forbid(unsafe_code)]

mod plot;

fn main() -> anyhow::Result<()> {
    let t: Vec<f64> = (0..100).map(|i| i as f64 * 0.01).collect();
    let y: Vec<f64> = t.iter().map(|t| (6.0 * t).sin()).collect();
    let fig = plot::Figure {
        title: "test".into(),
        cols: 2,
        panels: vec![
            plot::Panel { title: "a".into(), x_label: "t [s]".into(), y_label: "q [deg]".into(), series: vec![plot::Series::new("sin", &t, &y), plot::Series::reference("ref", &t, &t)] },
            plot::Panel { title: "b".into(), x_label: "t [s]".into(), y_label: "u [V]".into(), series: vec![plot::Series::new("sin", &t, &y)] },
        ],
    };
    fig.save_png(std::path::Path::new("/tmp/test_plot.png"))
}
