//! The paper's published numbers (Tables 3 and 4) and its figure scenes, built in so that a
//! replay works from any folder. The verdicts on its claims are in [`crate::verdict`].

/// One row of Tables 3 and 4. `None` settling = "impossible to determine".
pub struct PaperRow {
    /// The preset's name (`pi`, …, `mpc3`).
    pub controller: &'static str,
    /// Table 3: ISE [x, y].
    pub ise: [f64; 2],
    /// [T_x avg, T_x max, T_y avg, T_y max], s.
    pub settling: Option<[f64; 4]>,
}

/// Tables 3 and 4, one row per controller.
pub const TABLES: [PaperRow; 9] = [
    PaperRow {
        controller: "pi",
        ise: [7327.9, 2759.2],
        settling: None,
    },
    PaperRow {
        controller: "pd",
        ise: [1662.7, 4420.9],
        settling: None,
    },
    PaperRow {
        controller: "pid",
        ise: [483.9, 837.9],
        settling: Some([3.75, 7.0, 4.5, 9.0]),
    },
    PaperRow {
        controller: "lqr1",
        ise: [692.3, 825.6],
        settling: None,
    },
    PaperRow {
        controller: "lqr2",
        ise: [684.3, 793.7],
        settling: Some([4.0, 7.0, 5.5, 8.0]),
    },
    PaperRow {
        controller: "lqr3",
        ise: [676.0, 849.9],
        settling: Some([4.83, 6.0, 5.83, 8.0]),
    },
    PaperRow {
        controller: "mpc1",
        ise: [881.5, 498.0],
        settling: Some([3.17, 4.0, 5.17, 7.0]),
    },
    PaperRow {
        controller: "mpc2",
        ise: [1274.5, 1378.6],
        settling: None,
    },
    PaperRow {
        controller: "mpc3",
        ise: [373.7, 760.0],
        settling: Some([2.17, 3.0, 2.0, 2.0]),
    },
];

/// The paper figure scenes: (file stem, TOML text).
pub const SCENES: [(&str, &str); 9] = [
    (
        "fig03_mpc1",
        include_str!("../../../scenes/paper/fig03_mpc1.toml"),
    ),
    (
        "fig04_mpc2",
        include_str!("../../../scenes/paper/fig04_mpc2.toml"),
    ),
    (
        "fig05_mpc3",
        include_str!("../../../scenes/paper/fig05_mpc3.toml"),
    ),
    (
        "fig07_pi",
        include_str!("../../../scenes/paper/fig07_pi.toml"),
    ),
    (
        "fig08_pd",
        include_str!("../../../scenes/paper/fig08_pd.toml"),
    ),
    (
        "fig09_pid",
        include_str!("../../../scenes/paper/fig09_pid.toml"),
    ),
    (
        "fig10_lqr1",
        include_str!("../../../scenes/paper/fig10_lqr1.toml"),
    ),
    (
        "fig11_lqr2",
        include_str!("../../../scenes/paper/fig11_lqr2.toml"),
    ),
    (
        "fig12_lqr3",
        include_str!("../../../scenes/paper/fig12_lqr3.toml"),
    ),
];

/// The paper's row of a preset, if the paper tabulates it.
pub fn row(controller: &str) -> Option<&'static PaperRow> {
    TABLES.iter().find(|r| r.controller == controller)
}
