//! The viewer layout sent with every recording: the 3D plate on the left, the paper's figures
//! on the right (positions on top, servo angles below, the panel's and the contact's health at
//! the bottom).
//!
//! Written with Rerun's blueprint archetypes directly rather than its `Blueprint` builder,
//! because the builder cannot set a 3D view's eye or a plot's axis range and legend, and those
//! decide what a user sees when the file first opens:
//!
//! - the 3D eye sits above and in front of the plate, so the whole panel and the ball's path
//!   on it are in view;
//! - the position plots are ranged to where the run is (set-point, true, filtered and Kalman
//!   positions, plus a margin), so false panel readings far off the ball do not squash the run
//!   into a thin band; the raw readings start hidden (they would cover the true position),
//!   one click on their eye in the blueprint panel away;
//! - every time axis runs a fifth past the run's end, and the legends sit in that empty band
//!   at the right, clear of the data.
//!
//! Ids are fixed (a counter, not random UUIDs), so the same run gives the same blueprint.

use ballplate_lab::trace::TraceRow;
use rerun::blueprint::components::{
    AutoLayout, AutoViews, ColumnShare, ContainerKind, Corner2D, Eye3DKind, IncludedContent,
    LockRangeDuringZoom, PanelState, QueryExpression, RootContainer, RowShare, ViewClass,
};
use rerun::components::{Name, Position3D, Range1D, Vector3D, Visible};
use rerun::datatypes::{TimeInt, TimeRange, TimeRangeBoundary, Uuid};
use rerun::external::re_log_types::{BlueprintActivationCommand, StoreId};
use rerun::external::re_sdk_types::blueprint::archetypes::{
    ContainerBlueprint, EntityBehavior, EyeControls3D, PanelBlueprint, PlotLegend, ScalarAxis,
    TimeAxis, TimePanelBlueprint, ViewBlueprint, ViewContents, ViewportBlueprint,
};
use rerun::{AsComponents, RecordingStream, RecordingStreamBuilder, RecordingStreamResult};

use crate::geometry::RunMeta;
use crate::rrd::APPLICATION_ID;

const MM: f64 = 1000.0;

/// Extra time shown after the run's end, as a fraction of the run: room for the legends.
const LEGEND_ROOM: f64 = 0.2;

/// Margin around the run's positions in the position plots, as a fraction of their span
/// (at least 2 mm).
const POSITION_MARGIN: f64 = 0.15;

/// One node of the layout: a container of nodes or a view with its properties.
enum Node {
    Container {
        kind: ContainerKind,
        children: Vec<Node>,
        shares: Vec<f32>,
    },
    View {
        class: &'static str,
        name: String,
        origin: String,
        contents: Vec<String>,
        properties: Vec<(&'static str, Box<dyn AsComponents>)>,
        /// Entities in the view that start hidden (shown with the eye in the blueprint panel).
        hidden: Vec<String>,
    },
}

impl Node {
    fn row(children: Vec<Node>, shares: &[f32]) -> Node {
        Node::Container {
            kind: ContainerKind::Horizontal,
            children,
            shares: shares.to_vec(),
        }
    }

    fn column(children: Vec<Node>, shares: &[f32]) -> Node {
        Node::Container {
            kind: ContainerKind::Vertical,
            children,
            shares: shares.to_vec(),
        }
    }
}

/// The run's extent, which sets the plots' ranges.
struct Extent {
    duration_s: f64,
    /// [min, max] in mm of the x and y positions worth seeing.
    position_mm: [[f64; 2]; 2],
}

impl Extent {
    fn of(rows: &[TraceRow]) -> Extent {
        let duration_s = rows.last().map_or(1.0, |r| r.t).max(1e-3);
        let position_mm = [0, 1].map(|i| {
            let values = rows.iter().flat_map(|r| {
                [
                    r.setpoint[i],
                    r.true_pos[i],
                    r.filtered_pos[i],
                    r.kalman[2 * i],
                ]
            });
            let (lo, hi) = values
                .map(|v| v * MM)
                .filter(|v| v.is_finite())
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
                    (lo.min(v), hi.max(v))
                });
            if lo > hi {
                return [-10.0, 10.0];
            }
            let margin = (POSITION_MARGIN * (hi - lo)).max(2.0);
            [lo - margin, hi + margin]
        });
        Extent {
            duration_s,
            position_mm,
        }
    }
}

/// A time-series view over the run (with room for the legend after its end).
fn series(
    name: &str,
    origin: &str,
    contents: &[&str],
    extent: &Extent,
    range: Option<[f64; 2]>,
) -> Node {
    let end_ns = (extent.duration_s * (1.0 + LEGEND_ROOM) * 1e9) as i64;
    let mut properties: Vec<(&'static str, Box<dyn AsComponents>)> = vec![
        (
            "TimeAxis",
            Box::new(TimeAxis::new().with_view_range(TimeRange {
                start: TimeRangeBoundary::Absolute(TimeInt(0)),
                end: TimeRangeBoundary::Absolute(TimeInt(end_ns)),
            })),
        ),
        (
            "PlotLegend",
            Box::new(
                PlotLegend::new()
                    .with_corner(Corner2D::RightTop)
                    .with_visible(Visible::from(true)),
            ),
        ),
    ];
    if let Some([lo, hi]) = range {
        properties.push((
            "ScalarAxis",
            Box::new(
                ScalarAxis::new()
                    .with_range(Range1D::new(lo, hi))
                    .with_zoom_lock(LockRangeDuringZoom::from(false)),
            ),
        ));
    }
    Node::View {
        class: "TimeSeries",
        name: name.into(),
        origin: origin.into(),
        contents: if contents.is_empty() {
            vec!["$origin/**".into()]
        } else {
            contents.iter().map(|c| c.to_string()).collect()
        },
        properties,
        hidden: Vec::new(),
    }
}

/// A position plot: ranged to the run, the raw panel readings hidden until asked for.
fn position(name: &str, axis: usize, extent: &Extent) -> Node {
    let origin = ["plots/x", "plots/y"][axis];
    let mut node = series(name, origin, &[], extent, Some(extent.position_mm[axis]));
    if let Node::View { hidden, .. } = &mut node {
        hidden.push(format!("{origin}/panel"));
    }
    node
}

/// The 3D plate, seen from above and in front: the eye one plate-width in front of the panel
/// centre and 2.4 above it (22° from the vertical), far enough that the whole panel fits the
/// tall, narrow view beside the plots.
fn plate_view(meta: &RunMeta) -> Node {
    let g = &meta.geometry;
    let c = g.pivot_world_m;
    let w = g.plate_size_m[0].max(g.plate_size_m[1]);
    let eye = [c[0], c[1] - w, c[2] + 2.4 * w].map(|v| v as f32);
    let target = c.map(|v| v as f32);
    Node::View {
        class: "3D",
        name: "plate".into(),
        origin: "world".into(),
        contents: vec!["$origin/**".into()],
        properties: vec![(
            "EyeControls3D",
            Box::new(
                EyeControls3D::new()
                    .with_kind(Eye3DKind::Orbital)
                    .with_position(Position3D::new(eye[0], eye[1], eye[2]))
                    .with_look_target(Position3D::new(target[0], target[1], target[2]))
                    .with_eye_up(Vector3D::from([0.0, 0.0, 1.0])),
            ),
        )],
        hidden: Vec::new(),
    }
}

/// The whole layout for one run.
fn layout(meta: &RunMeta, rows: &[TraceRow]) -> Node {
    let e = Extent::of(rows);
    let positions = Node::row(
        vec![
            position("x position, mm", 0, &e),
            position("y position, mm", 1, &e),
        ],
        &[1.0, 1.0],
    );
    let controls = Node::row(
        vec![
            series("u1 = ϕ (servo x), deg", "plots/u1", &[], &e, None),
            series("u2 = θ (servo y), deg", "plots/u2", &[], &e, None),
        ],
        &[1.0, 1.0],
    );
    let health = Node::row(
        vec![
            series("normal force, N", "plots/normal_force", &[], &e, None),
            series(
                "panel dropouts, rejected samples, stall",
                "plots",
                &["/plots/dropouts", "/plots/rejected", "/plots/stalled"],
                &e,
                None,
            ),
            // 0/1 and 0-2 series of their own, not lost beside 50 dropouts a period.
            series(
                "faults acting, tick's flags",
                "plots",
                &["/plots/fault", "/plots/ball_lost", "/plots/dead_axis"],
                &e,
                None,
            ),
        ],
        &[1.0, 1.0, 1.0],
    );
    let figures = Node::column(vec![positions, controls, health], &[2.0, 2.0, 1.0]);
    Node::row(vec![plate_view(meta), figures], &[1.2, 2.0])
}

/// Gives blueprint ids in order, as UUIDs (the viewer parses them as such).
struct Ids(u64);

impl Ids {
    fn next(&mut self) -> Uuid {
        self.0 += 1;
        let mut bytes = [0u8; 16];
        bytes[..8].copy_from_slice(&0xba11_b1a7_0000_4000u64.to_be_bytes());
        bytes[8..].copy_from_slice(&(0x8000_0000_0000_0000 | self.0).to_be_bytes());
        Uuid { bytes }
    }
}

/// The hyphenated lower-case form, as blueprint paths spell a UUID.
fn hyphenated(id: &Uuid) -> String {
    let hex: String = id.bytes.iter().map(|b| format!("{b:02x}")).collect();
    format!(
        "{}-{}-{}-{}-{}",
        &hex[..8],
        &hex[8..12],
        &hex[12..16],
        &hex[16..20],
        &hex[20..]
    )
}

/// Logs `node` and its children; returns its id and blueprint path.
fn log_node(
    stream: &RecordingStream,
    node: &Node,
    ids: &mut Ids,
) -> RecordingStreamResult<(Uuid, String)> {
    match node {
        Node::Container {
            kind,
            children,
            shares,
        } => {
            let id = ids.next();
            let path = format!("container/{}", hyphenated(&id));
            let mut child_paths = Vec::new();
            for child in children {
                let (_, child_path) = log_node(stream, child, ids)?;
                child_paths.push(IncludedContent(child_path.into()));
            }
            let shares = shares.iter().copied();
            let mut arch = ContainerBlueprint::new(*kind).with_contents(child_paths);
            arch = match kind {
                ContainerKind::Vertical => arch.with_row_shares(shares.map(RowShare::from)),
                _ => arch.with_col_shares(shares.map(ColumnShare::from)),
            };
            stream.log(path.as_str(), &arch)?;
            Ok((id, path))
        }
        Node::View {
            class,
            name,
            origin,
            contents,
            properties,
            hidden,
        } => {
            let id = ids.next();
            let path = format!("view/{}", hyphenated(&id));
            stream.log(
                format!("{path}/ViewContents"),
                &ViewContents::new(contents.iter().map(|q| QueryExpression(q.as_str().into()))),
            )?;
            stream.log(
                path.as_str(),
                &ViewBlueprint::new(ViewClass(class.to_string().into()))
                    .with_display_name(Name::from(name.as_str()))
                    .with_space_origin(origin.as_str()),
            )?;
            for (property, archetype) in properties {
                stream.log(format!("{path}/{property}"), archetype.as_ref())?;
            }
            for entity in hidden {
                stream.log(
                    format!("{path}/ViewContents/overrides/{entity}/visualizers"),
                    &EntityBehavior::new().with_visible(Visible::from(false)),
                )?;
            }
            Ok((id, path))
        }
    }
}

/// Sends the layout of this run to `rec` as its active and default blueprint.
pub fn send(rec: &RecordingStream, meta: &RunMeta, rows: &[TraceRow]) -> Result<(), String> {
    let (stream, storage) = RecordingStreamBuilder::new(APPLICATION_ID)
        .recording_id("ballplate-blueprint")
        .blueprint()
        .memory()
        .map_err(|e| e.to_string())?;
    log_blueprint(&stream, meta, rows).map_err(|e| e.to_string())?;
    stream.flush_blocking().map_err(|e| e.to_string())?;
    let msgs = storage.take();
    let blueprint_id: StoreId = stream
        .store_info()
        .map(|info| info.store_id.clone())
        .ok_or("the blueprint stream has no store")?;
    rec.send_blueprint(
        msgs,
        BlueprintActivationCommand {
            blueprint_id,
            make_active: true,
            make_default: true,
        },
    );
    Ok(())
}

fn log_blueprint(
    stream: &RecordingStream,
    meta: &RunMeta,
    rows: &[TraceRow],
) -> RecordingStreamResult<()> {
    // The viewer identifies blueprint data by this timeline.
    stream.set_time_sequence("blueprint", 0);
    let (root, _) = log_node(stream, &layout(meta, rows), &mut Ids(0))?;
    stream.log(
        "viewport",
        &ViewportBlueprint::new()
            .with_root_container(RootContainer(root))
            .with_auto_layout(AutoLayout::from(false))
            .with_auto_views(AutoViews::from(false)),
    )?;
    // The views get the window: the selection and time panels start collapsed, one click
    // from open; the blueprint panel stays, with the eyes that show hidden series.
    stream.log(
        "selection_panel",
        &PanelBlueprint::new().with_state(PanelState::Collapsed),
    )?;
    stream.log(
        "time_panel",
        &TimePanelBlueprint::new().with_state(PanelState::Collapsed),
    )?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn row(t: f64, setpoint: f64, true_pos: f64, panel: f64) -> TraceRow {
        TraceRow {
            t,
            setpoint: [setpoint, 0.0],
            true_pos: [true_pos, 0.0],
            filtered_pos: [true_pos, 0.0],
            panel_pos: [panel, panel],
            kalman: [true_pos, 0.0, 0.0, 0.0],
            ..TraceRow::default()
        }
    }

    #[test]
    fn position_ranges_follow_the_run_not_the_false_readings() {
        // A 25 mm step with a false reading at -150 mm.
        let rows = [
            row(0.0, 0.025, 0.0, 0.0),
            row(1.0, 0.025, 0.027, -0.15),
            row(2.0, 0.025, 0.025, f64::NAN),
        ];
        let e = Extent::of(&rows);
        let [lo, hi] = e.position_mm[0];
        assert!(lo < 0.0 && lo > -10.0, "{lo}");
        assert!(hi > 27.0 && hi < 35.0, "{hi}");
        // An axis that never moves still gets a readable range.
        let [lo, hi] = e.position_mm[1];
        assert!(hi - lo >= 4.0, "{lo} {hi}");
        assert_eq!(e.duration_s, 2.0);
    }

    #[test]
    fn ids_are_uuids_in_order() {
        let mut ids = Ids(0);
        let a = hyphenated(&ids.next());
        let b = hyphenated(&ids.next());
        assert_eq!(a, "ba11b1a7-0000-4000-8000-000000000001");
        assert!(b.ends_with("02") && a.len() == 36);
    }
}
