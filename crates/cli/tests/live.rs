//! Watching a run in a viewer: `run --connect` with no viewer is a one-line error (exit 2)
//! before any work; `run --serve --rrd` hosts the run and writes the file; `run --connect
//! --rrd` streams to that server and writes the file; both files hold the same data as a plain
//! `run --rrd` of the same scene and seed. Ports are free ones the OS hands out.
#![cfg(unix)]

mod common;

use ballplate_record::{RrdData, read_rrd_data};
use common::{assert_bad_input, repo, scratch};
use std::io::{BufRead as _, BufReader, Read as _, Write as _};
use std::net::{TcpListener, TcpStream};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Output, Stdio};
use std::sync::mpsc;
use std::time::{Duration, Instant};

/// Generous: a short run takes seconds; a loaded machine may take far longer.
const PATIENCE: Duration = Duration::from_secs(300);

/// A port nothing listens on right now (the OS's pick, released at once).
fn free_port() -> u16 {
    TcpListener::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port()
}

fn short_scene(dir: &Path) -> PathBuf {
    let p = dir.join("short.toml");
    std::fs::write(&p, "duration_s = 2.0\n[controller]\npreset = \"mpc3\"\n").unwrap();
    p
}

fn command(args: &[&str]) -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_ballplate"));
    c.args(args)
        .current_dir(repo())
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped());
    common::with_default_signals(&mut c);
    c
}

/// Runs to the end, failing the test (not hanging it) after [`PATIENCE`].
fn run_within(args: &[&str]) -> Output {
    let mut child = command(args).spawn().expect("the ballplate binary runs");
    let started = Instant::now();
    while child.try_wait().unwrap().is_none() {
        if started.elapsed() > PATIENCE {
            child.kill().ok();
            panic!("ballplate {args:?} still runs after {PATIENCE:?}");
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    child.wait_with_output().unwrap()
}

fn assert_success(out: &Output) {
    assert!(
        out.status.success(),
        "exit {:?}: {}",
        out.status.code(),
        String::from_utf8_lossy(&out.stderr)
    );
}

fn data(path: &Path) -> RrdData {
    assert!(path.exists(), "{} was not written", path.display());
    let partial = format!("{}.partial", path.display());
    assert!(!Path::new(&partial).exists(), "{partial} left behind");
    read_rrd_data(path).unwrap()
}

/// The data of a plain `run --rrd` of `scene` with `extra` arguments.
fn plain(dir: &Path, scene: &str, extra: &[&str]) -> RrdData {
    let rrd = dir.join("plain.rrd");
    let mut args = vec!["run", scene, "--rrd", rrd.to_str().unwrap()];
    args.extend_from_slice(extra);
    assert_success(&run_within(&args));
    data(&rrd)
}

fn assert_same_data(a: &RrdData, b: &RrdData, what: &str) {
    assert_eq!(a.application_id, b.application_id, "{what}");
    assert!(!a.cells.is_empty(), "{what}: an empty recording");
    if a.cells != b.cells {
        let first = a
            .cells
            .iter()
            .zip(&b.cells)
            .find(|(x, y)| x != y)
            .map(|(x, y)| format!("{x}\n  vs\n{y}"));
        panic!(
            "{what}: {} cells against {}; first difference: {first:?}",
            a.cells.len(),
            b.cells.len()
        );
    }
}

#[test]
fn connect_with_no_viewer_is_one_line_and_exit_2_before_any_work() {
    let dir = scratch("live-none");
    let scene = short_scene(&dir);
    let rrd = dir.join("never.rrd");
    let url = format!("rerun+http://127.0.0.1:{}/proxy", free_port());
    let started = Instant::now();
    let out = run_within(&[
        "run",
        scene.to_str().unwrap(),
        "--connect",
        &url,
        "--rrd",
        rrd.to_str().unwrap(),
    ]);
    assert_bad_input(&out, &[&url]);
    assert!(!rrd.exists(), "a refused run wrote its file");
    assert!(started.elapsed() < Duration::from_secs(60), "it waited");

    // A URL that is no viewer's is refused the same way.
    let out = run_within(&["run", scene.to_str().unwrap(), "--connect", "http://x/y"]);
    assert_bad_input(&out, &["http://x/y"]);
}

#[test]
fn serve_on_a_port_in_use_is_one_line_and_exit_2() {
    let dir = scratch("live-busy");
    let scene = short_scene(&dir);
    let taken = TcpListener::bind("0.0.0.0:0").unwrap();
    let port = taken.local_addr().unwrap().port().to_string();
    let web = free_port().to_string();
    let out = run_within(&[
        "run",
        scene.to_str().unwrap(),
        "--serve",
        "--port",
        &port,
        "--web-viewer-port",
        &web,
    ]);
    assert_bad_input(&out, &[&port]);
}

/// `ballplate run --serve` in the background: the child and its stderr, line by line.
struct Server {
    child: Child,
    lines: mpsc::Receiver<String>,
}

impl Server {
    /// `ballplate run SCENE --serve` on the ports `grpc` and `web`, with `extra` arguments.
    fn serve(scene: &str, grpc: u16, web: u16, extra: &[&str]) -> Server {
        let (grpc, web) = (grpc.to_string(), web.to_string());
        let mut args = vec![
            "run",
            scene,
            "--serve",
            "--port",
            &grpc,
            "--web-viewer-port",
            &web,
        ];
        args.extend_from_slice(extra);
        Server::start(&args)
    }

    fn start(args: &[&str]) -> Server {
        let mut child = command(args).spawn().expect("the ballplate binary runs");
        let stderr = child.stderr.take().unwrap();
        let (tx, lines) = mpsc::channel();
        std::thread::spawn(move || {
            for line in BufReader::new(stderr).lines() {
                let Ok(line) = line else { break };
                if tx.send(line).is_err() {
                    break;
                }
            }
        });
        Server { child, lines }
    }

    /// Waits for the line that says it serves, failing if the command ends first.
    fn wait_serving(&mut self) -> String {
        let started = Instant::now();
        loop {
            match self.lines.recv_timeout(Duration::from_millis(100)) {
                Ok(line) if line.contains("serving the run") => return line,
                Ok(line) => panic!("unexpected stderr line: {line}"),
                Err(mpsc::RecvTimeoutError::Timeout) => {}
                Err(mpsc::RecvTimeoutError::Disconnected) => {
                    panic!("ballplate --serve ended: {:?}", self.child.wait())
                }
            }
            assert!(
                started.elapsed() < PATIENCE,
                "ballplate --serve does not serve after {PATIENCE:?}"
            );
        }
    }

    /// Ctrl-C, then the exit code.
    fn interrupt(mut self) -> Option<i32> {
        let pid = libc::pid_t::try_from(self.child.id()).unwrap();
        // SAFETY: kill(2) on the child we spawned and have not yet waited for.
        assert_eq!(unsafe { libc::kill(pid, libc::SIGINT) }, 0);
        let started = Instant::now();
        loop {
            if let Some(status) = self.child.try_wait().unwrap() {
                return status.code();
            }
            if started.elapsed() > PATIENCE {
                self.child.kill().ok();
                panic!("ballplate --serve did not stop on SIGINT");
            }
            std::thread::sleep(Duration::from_millis(20));
        }
    }
}

impl Drop for Server {
    fn drop(&mut self) {
        // A failed assertion must not leave the server running.
        if self.child.try_wait().ok().flatten().is_none() {
            self.child.kill().ok();
            self.child.wait().ok();
        }
    }
}

/// The status line and the start of the body of `GET /` at `port` on this machine.
fn http_get(port: u16) -> String {
    let mut s = TcpStream::connect(("127.0.0.1", port)).unwrap();
    s.set_read_timeout(Some(Duration::from_secs(30))).unwrap();
    write!(
        s,
        "GET / HTTP/1.1\r\nHost: 127.0.0.1:{port}\r\nConnection: close\r\n\r\n"
    )
    .unwrap();
    let mut buf = vec![0; 4096];
    let n = s.read(&mut buf).unwrap();
    String::from_utf8_lossy(&buf[..n]).into_owned()
}

#[test]
fn serve_and_connect_write_the_same_data_as_a_plain_run() {
    let dir = scratch("live-serve");
    let scene = short_scene(&dir);
    let scene = scene.to_str().unwrap();
    let (grpc, web) = (free_port(), free_port());
    let served = dir.join("served.rrd");
    let csv = dir.join("served.csv");
    let mut server = Server::serve(
        scene,
        grpc,
        web,
        &[
            "--seed",
            "7",
            "--rrd",
            served.to_str().unwrap(),
            "--csv",
            csv.to_str().unwrap(),
        ],
    );
    let line = server.wait_serving();
    assert!(line.contains(&format!(":{web}")), "{line}");
    assert!(
        line.contains(&format!("rerun+http://127.0.0.1:{grpc}/proxy")),
        "{line}"
    );

    // The run is over and its files are whole while it still serves.
    let plain_data = plain(&dir, scene, &["--seed", "7"]);
    assert_same_data(&data(&served), &plain_data, "--serve --rrd");
    assert!(csv.exists());

    // The browser's page is there.
    let page = http_get(web);
    assert!(page.starts_with("HTTP/1.1 200"), "{page}");

    // A second run streams to the first one's server, its file written besides.
    let connected = dir.join("connected.rrd");
    let out = run_within(&[
        "run",
        scene,
        "--seed",
        "7",
        "--connect",
        &format!("rerun+http://127.0.0.1:{grpc}/proxy"),
        "--rrd",
        connected.to_str().unwrap(),
        "--json",
    ]);
    assert_success(&out);
    assert!(
        out.stderr.is_empty(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let json: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(json["end"], "completed");
    assert_same_data(&data(&connected), &plain_data, "--connect --rrd");

    // Ctrl-C ends the serving; the run was complete, so that is a success.
    assert_eq!(server.interrupt(), Some(0));
}

#[test]
fn connect_at_the_physics_rate_writes_the_same_data_as_a_plain_run() {
    let dir = scratch("live-physics");
    let scene = short_scene(&dir);
    let scene = scene.to_str().unwrap();
    let (grpc, web) = (free_port(), free_port());
    let mut server = Server::serve(scene, grpc, web, &[]);
    server.wait_serving();
    let connected = dir.join("physics.rrd");
    let out = run_within(&[
        "run",
        scene,
        "--rate",
        "physics",
        "--connect",
        &format!("rerun+http://127.0.0.1:{grpc}/proxy"),
        "--rrd",
        connected.to_str().unwrap(),
    ]);
    assert_success(&out);
    let plain_data = plain(&dir, scene, &["--rate", "physics"]);
    assert_same_data(
        &data(&connected),
        &plain_data,
        "--rate physics --connect --rrd",
    );
    assert_eq!(server.interrupt(), Some(0));
}

/// The local addresses of the sockets listening on TCP `port` on this machine, from the
/// kernel's tables (`/proc/net/tcp`, `tcp6`): what `ss -ltn` shows.
#[cfg(target_os = "linux")]
fn listening_on(port: u16) -> Vec<String> {
    let mut found = Vec::new();
    for table in ["/proc/net/tcp", "/proc/net/tcp6"] {
        let Ok(text) = std::fs::read_to_string(table) else {
            continue;
        };
        for line in text.lines().skip(1) {
            let f: Vec<&str> = line.split_whitespace().collect();
            // local_address is HEXIP:HEXPORT; state 0A is LISTEN.
            let (Some(local), Some(&"0A")) = (f.get(1), f.get(3)) else {
                continue;
            };
            let Some((ip, p)) = local.split_once(':') else {
                continue;
            };
            if u16::from_str_radix(p, 16) != Ok(port) {
                continue;
            }
            found.push(match ip.len() {
                // IPv4, in the kernel's byte order (little-endian on this machine's word).
                8 => {
                    let v = u32::from_str_radix(ip, 16).unwrap();
                    std::net::Ipv4Addr::from(v.to_le_bytes()).to_string()
                }
                _ => format!("ipv6:{ip}"),
            });
        }
    }
    found
}

#[cfg(target_os = "linux")]
#[test]
fn serve_listens_on_the_loopback_unless_bound_elsewhere() {
    let dir = scratch("live-bind");
    let scene = short_scene(&dir);
    let scene = scene.to_str().unwrap();

    // By default both servers listen on 127.0.0.1 only, and the URLs say so.
    let (grpc, web) = (free_port(), free_port());
    let mut server = Server::serve(scene, grpc, web, &[]);
    let line = server.wait_serving();
    assert_eq!(listening_on(grpc), ["127.0.0.1"], "gRPC server");
    assert_eq!(listening_on(web), ["127.0.0.1"], "web viewer");
    assert!(line.contains(&format!("http://127.0.0.1:{web}")), "{line}");
    assert_eq!(server.interrupt(), Some(0));

    // --bind 0.0.0.0 serves to the network, and the page names this machine, not the
    // browser's own loopback.
    let (grpc, web) = (free_port(), free_port());
    let mut server = Server::serve(scene, grpc, web, &["--bind", "0.0.0.0"]);
    let line = server.wait_serving();
    assert_eq!(listening_on(grpc), ["0.0.0.0"], "gRPC server");
    assert_eq!(listening_on(web), ["0.0.0.0"], "web viewer");
    assert!(!line.contains("127.0.0.1"), "{line}");
    assert_eq!(server.interrupt(), Some(0));

    // A bad address is bad input, before any work.
    let out = run_within(&["run", scene, "--serve", "--bind", "localhost:80"]);
    assert_eq!(out.status.code(), Some(2));
}
