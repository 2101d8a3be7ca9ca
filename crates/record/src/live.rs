//! Watching a run in a Rerun viewer: streaming the recording to a viewer that is already
//! running ([`Live::Connect`], `ballplate run --connect`), or hosting a gRPC server and the web
//! viewer for a browser ([`Live::Serve`], `ballplate run --serve`).
//!
//! Either one goes together with the `.rrd` file: the recording is logged once into a
//! `RecordingStream` whose sinks are the gRPC sink and a memory sink (Rerun's `set_sinks`), so
//! the viewer and the file get the same messages. The finished run is streamed, not each period
//! as it is simulated: the recording's columns (`send_columns`) and the ball's whole path are
//! known only at the end, and logging them the same way keeps the file identical in data to a
//! plain `--rrd` run ([`crate::read_rrd_data`] compares two recordings).
//!
//! [`probe`] proves before any work that the viewer listens (a TCP connect with a short
//! timeout) or that the ports to serve on are free, so a missing viewer is a one-line error,
//! never a hang.

use std::any::Any;
use std::net::{IpAddr, Ipv4Addr, SocketAddr, TcpListener, TcpStream, ToSocketAddrs as _};
use std::time::Duration;

use rerun::external::re_uri::RedapUri;
use rerun::sink::{GrpcSink, LogSink, MemorySink, MemorySinkStorage};
use rerun::web_viewer::WebViewerConfig;
use rerun::{MemoryLimit, RecordingStream, RecordingStreamBuilder, ServerOptions};

/// The URL `--connect` streams to when it names none: a Rerun viewer on this machine
/// (`rerun` listens there by default).
pub const DEFAULT_CONNECT_URL: &str = "rerun+http://127.0.0.1:9876/proxy";

/// The gRPC port `--serve` listens on by default (Rerun's own default).
pub const DEFAULT_GRPC_PORT: u16 = 9876;

/// The port of the web viewer `--serve` hosts by default (Rerun's own default).
pub const DEFAULT_WEB_VIEWER_PORT: u16 = 9090;

/// The address `--serve` listens on by default: this machine only. Serving to the network
/// (`--bind 0.0.0.0`, or one interface's address) is the user's choice, as with TensorBoard's
/// `--bind_all` and Jupyter's `--ip`: anyone who reaches the port can open the recording.
pub const DEFAULT_SERVE_ADDR: IpAddr = IpAddr::V4(Ipv4Addr::LOCALHOST);

/// How long [`probe`] waits for a viewer to accept a connection.
const PROBE_TIMEOUT: Duration = Duration::from_secs(2);

/// How long the recording may take to reach a viewer once the run is logged.
const FLUSH_TIMEOUT: Duration = Duration::from_secs(120);

/// Where a run is watched besides its file.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Live {
    /// Stream to the gRPC server of a running viewer at this `rerun+http://HOST:PORT/proxy`.
    Connect(String),
    /// Host a gRPC server on `grpc_port` and the web viewer on `web_port`, both listening on
    /// `bind` only.
    Serve {
        /// The address both servers listen on ([`DEFAULT_SERVE_ADDR`] unless the user
        /// chooses another).
        bind: IpAddr,
        /// The gRPC port viewers connect to (`rerun --connect rerun+http://HOST:PORT/proxy`).
        grpc_port: u16,
        /// The port of the web viewer's HTTP server (open `http://HOST:PORT` in a browser).
        web_port: u16,
    },
}

/// Why the run cannot be watched.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct LiveError {
    /// True when the request itself is at fault (a bad URL, no viewer listening, a port in
    /// use), found before any work; false for a failure while streaming.
    pub input: bool,
    /// One sentence naming the URL or port.
    pub message: String,
}

impl std::fmt::Display for LiveError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.message)
    }
}

impl std::error::Error for LiveError {}

fn input(message: String) -> LiveError {
    LiveError {
        input: true,
        message,
    }
}

/// The host and port of a `rerun+http://HOST:PORT/proxy` URL, or why it is not one.
fn proxy_addr(url: &str) -> Result<(String, u16), LiveError> {
    match url.parse::<RedapUri>() {
        Ok(RedapUri::Proxy(uri)) => Ok((uri.origin.host.to_string(), uri.origin.port)),
        Ok(_) => Err(input(format!(
            "--connect {url}: not a viewer's proxy URL (expected rerun+http://HOST:PORT/proxy)"
        ))),
        Err(e) => Err(input(format!(
            "--connect {url}: not a Rerun URL ({e}; expected rerun+http://HOST:PORT/proxy)"
        ))),
    }
}

/// Proves the run can be watched before any work: a viewer accepts a TCP connection at the
/// `Connect` URL within two seconds, or the `Serve` ports are free to listen on.
pub fn probe(live: &Live) -> Result<(), LiveError> {
    match live {
        Live::Connect(url) => {
            let (host, port) = proxy_addr(url)?;
            let host = host.trim_start_matches('[').trim_end_matches(']');
            let addrs: Vec<SocketAddr> = (host, port)
                .to_socket_addrs()
                .map_err(|e| input(format!("--connect {url}: cannot resolve {host} ({e})")))?
                .collect();
            let mut last = None;
            for addr in &addrs {
                match TcpStream::connect_timeout(addr, PROBE_TIMEOUT) {
                    Ok(_) => return Ok(()),
                    Err(e) => last = Some(e),
                }
            }
            let why = last.map_or_else(|| "no address".to_string(), |e| e.to_string());
            Err(input(format!(
                "no Rerun viewer is listening at {url} ({why}); start one with `rerun`, or use --serve"
            )))
        }
        Live::Serve {
            bind,
            grpc_port,
            web_port,
        } => {
            if *grpc_port == 0 || *web_port == 0 {
                return Err(input("--serve: a port must be given, not 0".to_string()));
            }
            if grpc_port == web_port {
                return Err(input(format!(
                    "--serve: the gRPC server and the web viewer cannot share port {grpc_port}"
                )));
            }
            for (what, port) in [("gRPC server", grpc_port), ("web viewer", web_port)] {
                TcpListener::bind((*bind, *port)).map_err(|e| {
                    input(format!(
                        "--serve: cannot host the {what} on {} ({e})",
                        SocketAddr::new(*bind, *port)
                    ))
                })?;
            }
            Ok(())
        }
    }
}

/// The host part of the URLs a server listening on `bind` is reached at: the address itself,
/// or for every interface (`0.0.0.0`, `::`) this machine's name.
fn url_host(bind: IpAddr) -> String {
    match bind {
        IpAddr::V4(a) if !a.is_unspecified() => a.to_string(),
        IpAddr::V6(a) if !a.is_unspecified() => format!("[{a}]"),
        _ => host_name().unwrap_or_else(|| "127.0.0.1".to_string()),
    }
}

/// This machine's host name, as `hostname` prints it.
#[cfg(unix)]
fn host_name() -> Option<String> {
    let mut buf = [0u8; 256];
    // SAFETY: the buffer is valid for its length; gethostname writes at most that many bytes.
    let rc = unsafe { libc::gethostname(buf.as_mut_ptr().cast(), buf.len()) };
    if rc != 0 {
        return None;
    }
    let end = buf.iter().position(|&b| b == 0)?;
    let name = std::str::from_utf8(&buf[..end]).ok()?;
    (!name.is_empty()).then(|| name.to_string())
}

#[cfg(not(unix))]
fn host_name() -> Option<String> {
    None
}

/// `text` with every byte but ASCII letters and digits written `%XX`, as a URL's query wants it.
fn percent_encoded(text: &str) -> String {
    text.bytes()
        .map(|b| {
            if b.is_ascii_alphanumeric() {
                char::from(b).to_string()
            } else {
                format!("%{b:02X}")
            }
        })
        .collect()
}

/// A recording on its way to a viewer, and to memory when a file is wanted too.
pub(crate) struct Stream {
    pub rec: RecordingStream,
    pub storage: Option<MemorySinkStorage>,
    web: Option<Box<dyn Any>>,
    grpc_url: String,
    web_page: Option<String>,
}

impl Stream {
    /// Opens the stream: `builder`'s recording goes to the viewer of `live` and, with `memory`,
    /// to a memory sink besides.
    pub fn open(
        builder: RecordingStreamBuilder,
        live: &Live,
        memory: bool,
    ) -> Result<Stream, LiveError> {
        let failed = |e: String| LiveError {
            input: false,
            message: e,
        };
        let rec = builder
            .buffered()
            .map_err(|e| failed(format!("cannot start the recording: {e}")))?;
        let mut sinks: Vec<Box<dyn LogSink>> = Vec::new();
        let (mut web, mut web_page) = (None, None);
        let grpc_url = match live {
            Live::Connect(url) => {
                let Ok(RedapUri::Proxy(uri)) = url.parse::<RedapUri>() else {
                    return Err(proxy_addr(url).err().unwrap_or_else(|| input(url.clone())));
                };
                sinks.push(Box::new(GrpcSink::new(uri)));
                url.clone()
            }
            Live::Serve {
                bind,
                grpc_port,
                web_port,
            } => {
                let options = ServerOptions {
                    memory_limit: MemoryLimit::from_fraction_of_total(0.25),
                    ..Default::default()
                };
                let bind_ip = bind.to_string();
                let server = rerun::grpc_server::GrpcServerSink::new(&bind_ip, *grpc_port, options)
                    .map_err(|e| {
                        input(format!(
                            "--serve: {}: {e}",
                            SocketAddr::new(*bind, *grpc_port)
                        ))
                    })?;
                // The URLs name the address served on, so a browser elsewhere connects to
                // this machine and not to its own.
                let host = url_host(*bind);
                let grpc_url = format!("rerun+http://{host}:{grpc_port}/proxy");
                let viewer = rerun::serve_web_viewer(WebViewerConfig {
                    bind_ip,
                    web_port: (*web_port).into(),
                    connect_to: vec![grpc_url.clone()],
                    open_browser: false,
                    ..Default::default()
                })
                .map_err(|e| {
                    input(format!(
                        "--serve: cannot host the web viewer on {} ({e})",
                        SocketAddr::new(*bind, *web_port)
                    ))
                })?;
                let page = format!(
                    "http://{host}:{web_port}?url={}",
                    percent_encoded(&grpc_url)
                );
                sinks.push(Box::new(server));
                web = Some(Box::new(viewer) as Box<dyn Any>);
                web_page = Some(page);
                grpc_url
            }
        };
        let storage = memory.then(|| {
            let sink = MemorySink::new(rec.clone());
            let storage = sink.buffer();
            sinks.push(Box::new(sink));
            storage
        });
        rec.set_sinks(sinks);
        Ok(Stream {
            rec,
            storage,
            web,
            grpc_url,
            web_page,
        })
    }

    /// Waits until everything logged has reached the viewer (or a generous timeout passes).
    pub fn flush(&self) -> Result<(), LiveError> {
        self.rec
            .flush_with_timeout(FLUSH_TIMEOUT)
            .map_err(|e| LiveError {
                input: false,
                message: format!("cannot stream to {}: {e}", self.grpc_url),
            })
    }

    /// The stream as the caller keeps it (the servers of `--serve` live as long as it does).
    pub fn into_watched(self) -> Watched {
        Watched {
            _rec: self.rec,
            _web: self.web,
            grpc_url: self.grpc_url,
            web_page: self.web_page,
        }
    }
}

/// A run streamed to a viewer. For [`Live::Serve`] the gRPC server and the web viewer keep
/// serving the recording until this is dropped; for [`Live::Connect`] dropping it closes the
/// connection (everything was flushed before).
pub struct Watched {
    _rec: RecordingStream,
    _web: Option<Box<dyn Any>>,
    grpc_url: String,
    web_page: Option<String>,
}

impl Watched {
    /// The gRPC URL the recording went to: the viewer's for `Connect`, the one a viewer
    /// connects to (`rerun --connect URL`) for `Serve`.
    pub fn grpc_url(&self) -> &str {
        &self.grpc_url
    }

    /// `Serve`: the web viewer's page, connected to the gRPC server (open it in a browser).
    pub fn web_page(&self) -> Option<&str> {
        self.web_page.as_deref()
    }
}
