//! `ballplate plot`: what a run's picture marks comes from its table, sweep plots read columns
//! by name, and every bad input is exit 2 with one line.

mod common;

use common::{assert_bad_input, ballplate, scratch};
use std::path::{Path, PathBuf};

/// A run CSV of `n` periods in the run schema, stalled in `stalled` periods and with panel
/// dropouts in `dropouts` periods; every other field a plausible number.
fn run_csv(dir: &Path, name: &str, n: usize, stalled: &[usize], dropouts: &[usize]) -> PathBuf {
    let header = ballplate_record::CSV_HEADER;
    let mut text = format!("{header}\n");
    for i in 0..n {
        let fields: Vec<String> = header
            .split(',')
            .map(|col| match col {
                "t_s" => format!("{}", i as f64 * 0.05),
                "stalled" => u8::from(stalled.contains(&i)).to_string(),
                "dropouts" => u8::from(dropouts.contains(&i)).to_string(),
                // A missing panel reading, as the recorder writes it, in one period.
                "x_filtered_mm" if i == 3 => String::new(),
                _ => format!("{}", (i as f64 * 0.1).sin()),
            })
            .collect();
        text.push_str(&fields.join(","));
        text.push('\n');
    }
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

fn arg(p: &Path) -> &str {
    p.to_str().unwrap()
}

#[test]
fn a_run_plot_marks_each_stall_and_every_dropout_of_its_table() {
    let d = scratch("plot-marks");
    // Two stalls (periods 10-14 and 30), dropouts in four periods.
    let stalled: Vec<usize> = (10..15).chain([30]).collect();
    let csv = run_csv(&d, "run.csv", 60, &stalled, &[2, 7, 40, 41]);
    let svg = d.join("run.svg");
    let out = ballplate(&["plot", arg(&csv), "-o", arg(&svg)]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = std::fs::read_to_string(&svg).unwrap();
    // Stall shading: one rectangle per stall in each of the x and y panels, plus the legend's.
    let stall_rects = text.matches("fill=\"#FF0000\"").count();
    assert_eq!(stall_rects, 2 * 2 + 1, "stall rectangles");
    // Dropout ticks: one per period with dropouts in each position panel, plus the legend's.
    let ticks = text.matches("stroke=\"#9400D3\"").count();
    assert_eq!(ticks, 4 * 2 + 1, "dropout ticks");
    assert!(!svg.with_extension("partial.svg").exists());
}

#[test]
fn several_runs_are_columns_of_a_png() {
    let d = scratch("plot-columns");
    let a = run_csv(&d, "a.csv", 40, &[], &[]);
    let b = run_csv(&d, "b.csv", 40, &[5], &[]);
    let png = d.join("ab.png");
    let out = ballplate(&["plot", arg(&a), arg(&b), "-o", arg(&png)]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let bytes = std::fs::read(&png).unwrap();
    assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n");
    // IHDR: width and height, big-endian, at bytes 16..24; one 560-pixel column per run.
    let width = u32::from_be_bytes(bytes[16..20].try_into().unwrap());
    let height = u32::from_be_bytes(bytes[20..24].try_into().unwrap());
    assert_eq!((width, height), (2 * 560, 820));
}

/// A sweep table as `ballplate sweep` writes it, with an `end` column and a column it may
/// gain later, to show that columns are read by name.
fn sweep_csv(dir: &Path) -> PathBuf {
    let mut text = String::from(
        "index,plant.ball.rolling_resistance,plant.servo.deadband_us,seed,end,ise_x,ise_y,settling_x_avg_s,settling_y_avg_s,stalled_s,extra\n",
    );
    let mut i = 0;
    for db in [0.0, 5.0] {
        for mu in [0.0, 0.001, 0.002] {
            for seed in [0, 1] {
                let stalled = mu * 1000.0 * (1.0 + db) + seed as f64;
                let _ = std::fmt::Write::write_fmt(
                    &mut text,
                    format_args!("{i},{mu},{db},{seed},completed,1,2,,1.5,{stalled},x\n"),
                );
                i += 1;
            }
        }
    }
    let p = dir.join("sweep.csv");
    std::fs::write(&p, text).unwrap();
    p
}

/// The text of every `<text>` element of an SVG, trimmed.
fn svg_texts(svg: &str) -> Vec<String> {
    svg.split("<text")
        .skip(1)
        .filter_map(|t| {
            let body = &t[t.find('>')? + 1..];
            Some(body[..body.find("</text>")?].trim().to_owned())
        })
        .collect()
}

#[test]
fn a_sweep_plots_lines_and_a_heat_map_of_the_cell_means() {
    let d = scratch("plot-sweep");
    let csv = sweep_csv(&d);
    let lines = d.join("lines.svg");
    let out = ballplate(&[
        "plot",
        arg(&csv),
        "--x",
        "plant.ball.rolling_resistance",
        "--metric",
        "stalled_s",
        "-o",
        arg(&lines),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = std::fs::read_to_string(&lines).unwrap();
    // One line per dead band, named in the legend.
    assert!(text.contains("deadband_us=0") && text.contains("deadband_us=5"));

    let heat = d.join("heat.svg");
    let out = ballplate(&[
        "plot",
        arg(&csv),
        "--x",
        "plant.ball.rolling_resistance",
        "--y",
        "plant.servo.deadband_us",
        "--metric",
        "stalled_s",
        "-o",
        arg(&heat),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let texts = svg_texts(&std::fs::read_to_string(&heat).unwrap());
    // The cell (μ 0.002, dead band 5) holds the mean of seeds 0 and 1: 2·6 + 0.5 = 12.5;
    // (0, 0) holds 0.5.
    assert!(
        texts.iter().any(|t| t == "12.5"),
        "no cell says 12.5: {texts:?}"
    );
    assert!(
        texts.iter().any(|t| t == "0.500"),
        "no cell says 0.500: {texts:?}"
    );
    assert!(
        !texts.iter().any(|t| t == "13.0"),
        "a cell holds a sum, not a mean"
    );
}

#[test]
fn bad_plot_input_exits_2_with_one_line() {
    let d = scratch("plot-bad");
    let run = run_csv(&d, "run.csv", 20, &[], &[]);
    let sweep = sweep_csv(&d);
    let missing = d.join("missing.csv");
    let png = d.join("p.png");
    let key = "plant.ball.rolling_resistance";
    let cases: Vec<(Vec<&str>, Vec<&str>)> = vec![
        (
            vec!["plot", arg(&missing)],
            vec!["missing.csv", "cannot read"],
        ),
        // A sweep table where a run is expected: another schema.
        (
            vec!["plot", arg(&sweep), "-o", arg(&png)],
            vec!["sweep.csv", "t_s", "run CSV"],
        ),
        // A run CSV where a sweep table is expected.
        (
            vec![
                "plot",
                arg(&run),
                "--x",
                key,
                "--metric",
                "ise",
                "-o",
                arg(&png),
            ],
            vec!["run.csv", "index", "sweep table"],
        ),
        (
            vec![
                "plot",
                arg(&sweep),
                "--x",
                key,
                "--metric",
                "ise_z",
                "-o",
                arg(&png),
            ],
            vec!["ise_z", "stalled_s"],
        ),
        (
            vec![
                "plot",
                arg(&sweep),
                "--x",
                "plant.ball.mass_kg",
                "--metric",
                "ise",
                "-o",
                arg(&png),
            ],
            vec!["plant.ball.mass_kg", "plant.servo.deadband_us"],
        ),
        (
            vec!["plot", arg(&sweep), "--x", key, "-o", arg(&png)],
            vec!["--metric"],
        ),
        (
            vec!["plot", arg(&run), "-o", "run.jpg"],
            vec!["run.jpg", ".png or .svg"],
        ),
    ];
    for (args, names) in cases {
        let out = ballplate(&args);
        assert_bad_input(&out, &names);
        assert!(!png.exists(), "{args:?} left a picture");
    }
}

#[test]
fn a_recording_at_the_physics_rate_plots_its_high_rate_series() {
    let d = scratch("plot-rrd");
    let scene = "scenes/studies/drop_level.toml";
    let fast = d.join("fast.rrd");
    let slow = d.join("slow.rrd");
    for (rrd, rate) in [(&fast, "physics"), (&slow, "control")] {
        let out = ballplate(&[
            "run",
            scene,
            "--set",
            "duration_s=0.2",
            "--rrd",
            arg(rrd),
            "--rate",
            rate,
        ]);
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
    }
    let svg = d.join("h.svg");
    let entity = "physics/ball/height_mm";
    let out = ballplate(&["plot", arg(&fast), "--entity", entity, "-o", arg(&svg)]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    // One polyline of 200 points (0.2 s at 1 ms) for the series.
    let text = std::fs::read_to_string(&svg).unwrap();
    let longest = text
        .split("points=\"")
        .skip(1)
        .map(|p| p[..p.find('"').unwrap()].split_whitespace().count())
        .max()
        .unwrap();
    assert!(longest >= 150, "the series has only {longest} points");
    // The 20 Hz recording has no high-rate series: bad input, naming the way to get one.
    let png = d.join("h.png");
    let out = ballplate(&["plot", arg(&slow), "--entity", entity, "-o", arg(&png)]);
    assert_bad_input(&out, &["slow.rrd", entity, "--rate physics"]);
    assert!(!png.exists());
}

#[test]
fn replay_plots_writes_a_picture_beside_each_recording() {
    let d = scratch("replay-plots");
    let out = ballplate(&["replay", "--out", arg(&d), "--plots", "--jobs", "2"]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let mut n = 0;
    for entry in std::fs::read_dir(&d).unwrap() {
        let rrd = entry.unwrap().path();
        if rrd.extension().is_some_and(|e| e == "rrd") {
            let png = rrd.with_extension("png");
            let bytes = std::fs::read(&png).unwrap_or_else(|_| panic!("no {}", png.display()));
            assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n", "{}", png.display());
            n += 1;
        }
    }
    assert_eq!(n, 9, "nine figures");
}
