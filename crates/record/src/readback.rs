//! Reads a `.rrd` back with Rerun's own decoder and summarises what is in it: which entities,
//! how many rows each has on `sim_time`, and whether a blueprint came along. This is how tests
//! check a recording without a viewer.

use std::collections::{BTreeMap, BTreeSet};
use std::fs::File;
use std::io::BufReader;
use std::path::Path;

use rerun::TimelineName;
use rerun::external::arrow::array::{Array as _, StringArray};
use rerun::external::re_log_encoding::DecoderApp;
use rerun::log::{Chunk, LogMsg};

use crate::RecordError;
use crate::rrd::SIM_TIME;

/// What one entity holds.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct EntitySummary {
    /// Rows on the `sim_time` timeline, empty (cleared) rows included.
    pub rows: usize,
    /// Of those, the rows that carry data (a NaN reading is logged as an empty row).
    pub rows_with_data: usize,
    /// Distinct `sim_time` values.
    pub time_points: usize,
    /// First and last `sim_time`, s.
    pub first_s: Option<f64>,
    /// Last `sim_time`, s.
    pub last_s: Option<f64>,
    /// Static rows (valid at every time: styling, coordinates, properties).
    pub static_rows: usize,
    /// Every string of its static rows (text components such as the run's properties).
    pub static_texts: Vec<String>,
}

/// What a recording holds, per entity path (written without the leading `/`, e.g.
/// `plots/x/setpoint`).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct RrdSummary {
    /// Application id of the recording store.
    pub application_id: Option<String>,
    /// Per entity path of the recording store (blueprint entities are not listed).
    pub entities: BTreeMap<String, EntitySummary>,
    /// True when the file holds a blueprint store.
    pub has_blueprint: bool,
    /// True when the file also tells the viewer to activate that blueprint.
    pub blueprint_activated: bool,
    /// Entity paths of the blueprint store (`viewport`, `view/<id>/EyeControls3D`, …).
    pub blueprint_paths: BTreeSet<String>,
}

impl RrdSummary {
    /// All entity paths of the recording.
    pub fn entity_paths(&self) -> impl Iterator<Item = &str> {
        self.entities.keys().map(String::as_str)
    }

    /// The summary of one entity, `None` if the recording does not have it.
    pub fn entity(&self, path: &str) -> Option<&EntitySummary> {
        self.entities.get(path.trim_start_matches('/'))
    }

    /// Rows of `path` on `sim_time` (0 when absent).
    pub fn sim_time_rows(&self, path: &str) -> usize {
        self.entity(path).map_or(0, |e| e.rows)
    }
}

#[derive(Default)]
struct Accumulator {
    rows: usize,
    rows_with_data: usize,
    times_ns: BTreeSet<i64>,
    static_rows: usize,
    static_texts: Vec<String>,
}

/// Every message of the recording at `path`, decoded.
fn messages(path: &Path) -> Result<Vec<LogMsg>, RecordError> {
    let err = |e: String| RecordError::read_rrd(path, e);
    let file = File::open(path).map_err(|e| err(e.to_string()))?;
    DecoderApp::decode_eager(BufReader::new(file))
        .map_err(|e| err(format!("not a Rerun recording ({e})")))?
        .map(|msg| msg.map_err(|e| err(format!("corrupt data ({e})"))))
        .collect()
}

/// Decodes the recording at `path` and summarises it.
pub fn read_rrd_summary(path: &Path) -> Result<RrdSummary, RecordError> {
    let err = |e: String| RecordError::read_rrd(path, e);
    let mut summary = RrdSummary::default();
    let mut acc: BTreeMap<String, Accumulator> = BTreeMap::new();
    for msg in messages(path)? {
        match msg {
            LogMsg::SetStoreInfo(info) => {
                let id = &info.info.store_id;
                if id.is_blueprint() {
                    summary.has_blueprint = true;
                } else {
                    summary.application_id = Some(id.application_id().to_string());
                }
            }
            LogMsg::BlueprintActivationCommand(_) => summary.blueprint_activated = true,
            LogMsg::ArrowMsg(store_id, arrow_msg) => {
                let chunk = Chunk::from_arrow_msg(&arrow_msg)
                    .map_err(|e| err(format!("undecodable chunk ({e})")))?;
                if store_id.is_blueprint() {
                    summary.has_blueprint = true;
                    let path = chunk.entity_path().to_string();
                    summary
                        .blueprint_paths
                        .insert(path.trim_start_matches('/').to_owned());
                    continue;
                }
                add_chunk(&mut acc, &chunk);
            }
        }
    }

    summary.entities = acc
        .into_iter()
        .map(|(path, a)| {
            let s = EntitySummary {
                rows: a.rows,
                rows_with_data: a.rows_with_data,
                time_points: a.times_ns.len(),
                first_s: a.times_ns.first().map(|&t| t as f64 * 1e-9),
                last_s: a.times_ns.last().map(|&t| t as f64 * 1e-9),
                static_rows: a.static_rows,
                static_texts: a.static_texts,
            };
            (path, s)
        })
        .collect();
    Ok(summary)
}

fn add_chunk(acc: &mut BTreeMap<String, Accumulator>, chunk: &Chunk) {
    let path = chunk.entity_path().to_string();
    let a = acc
        .entry(path.trim_start_matches('/').to_owned())
        .or_default();
    if chunk.is_static() {
        a.static_rows += chunk.num_rows();
        for list in chunk.components().list_arrays() {
            if let Some(strings) = list.values().as_any().downcast_ref::<StringArray>() {
                a.static_texts
                    .extend(strings.iter().flatten().map(str::to_owned));
            }
        }
        return;
    }
    let Some(times) = chunk.timelines().get(&TimelineName::from(SIM_TIME)) else {
        return;
    };
    a.rows += chunk.num_rows();
    a.times_ns.extend(times.times_raw().iter().copied());
    let columns: Vec<_> = chunk.components().list_arrays().collect();
    a.rows_with_data += (0..chunk.num_rows())
        .filter(|&i| {
            columns
                .iter()
                .any(|c| c.is_valid(i) && c.value_length(i) > 0)
        })
        .count();
}

/// All the data of a recording, cell by cell, in an order that does not depend on how Rerun
/// chunked it: two recordings of the same run compare equal although their recording ids,
/// row ids and chunk boundaries differ (a recording written beside a live stream and one
/// written alone, say).
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct RrdData {
    /// Application id of the recording store.
    pub application_id: Option<String>,
    /// One line per logged cell, sorted: the store (`recording` or `blueprint`), the entity
    /// path, the row's times (`timeline=value` on every timeline but the wall-clock `log_time`
    /// and `log_tick`, or `static`), the component and its value. A component a row did not
    /// log (a null cell of a chunk) is no cell, and neither is the recording's wall-clock
    /// start time (`RecordingInfo:start_time`).
    pub cells: Vec<String>,
}

/// Timelines whose values are wall-clock facts of the logging, not of the run.
const WALL_CLOCK_TIMELINES: [&str; 2] = ["log_time", "log_tick"];

/// Components that are wall-clock facts of the logging too: when the recording started.
const WALL_CLOCK_COMPONENTS: [&str; 1] = ["RecordingInfo:start_time"];

/// Decodes the recording at `path` and lists all of its data ([`RrdData`]).
pub fn read_rrd_data(path: &Path) -> Result<RrdData, RecordError> {
    let err = |e: String| RecordError::read_rrd(path, e);
    let mut data = RrdData::default();
    for msg in messages(path)? {
        match msg {
            LogMsg::SetStoreInfo(info) if !info.info.store_id.is_blueprint() => {
                data.application_id = Some(info.info.store_id.application_id().to_string());
            }
            LogMsg::ArrowMsg(store_id, arrow_msg) => {
                let chunk = Chunk::from_arrow_msg(&arrow_msg)
                    .map_err(|e| err(format!("undecodable chunk ({e})")))?;
                let store = if store_id.is_blueprint() {
                    "blueprint"
                } else {
                    "recording"
                };
                add_cells(&mut data.cells, store, &chunk);
            }
            _ => {}
        }
    }
    data.cells.sort();
    Ok(data)
}

fn add_cells(cells: &mut Vec<String>, store: &str, chunk: &Chunk) {
    let entity = chunk.entity_path().to_string();
    let mut timelines: Vec<_> = chunk
        .timelines()
        .iter()
        .filter(|(name, _)| !WALL_CLOCK_TIMELINES.contains(&name.as_str()))
        .collect();
    timelines.sort_by(|a, b| a.0.as_str().cmp(b.0.as_str()));
    let mut columns: Vec<_> = chunk.components().values().collect();
    columns.sort_by_key(|c| format!("{:?}", c.descriptor));
    for row in 0..chunk.num_rows() {
        let times = if chunk.is_static() {
            "static".to_string()
        } else {
            let t: Vec<String> = timelines
                .iter()
                .map(|(name, col)| format!("{}={}", name.as_str(), col.times_raw()[row]))
                .collect();
            t.join(",")
        };
        // A null cell is a component the row did not log (chunks join rows of different
        // components); an empty list is a logged "nothing here" and is kept.
        for c in columns.iter().filter(|c| {
            c.list_array.is_valid(row)
                && !WALL_CLOCK_COMPONENTS.contains(&c.descriptor.component.as_str())
        }) {
            cells.push(format!(
                "{store} {entity} [{times}] {:?} {:?}",
                c.descriptor,
                c.list_array.value(row)
            ));
        }
    }
}
