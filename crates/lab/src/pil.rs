//! Processor in the loop: the firmware's tick on an emulated Cortex-M4F, in lock-step with the
//! twin. The `pil` image of `firmware/` runs under `qemu-system-arm -M netduinoplus2`; each
//! control period the runner sends it the period's raw panel samples and the set-point over
//! semihosting and gets the tick's output back (protocol in `firmware/src/bin/pil.rs`). Floats
//! cross as their bits, so a PIL run can be compared with a SIL run bit for bit.

use ballplate_control::wire::{CONFIG_WORDS_MAX, TICK_WORDS, decode_tick, encode_config};
use ballplate_control::{ControlLoop, Controller, LoopConfig, TickOutput};
use std::fmt::Write as _;
use std::io::{BufRead, BufReader, Write};
use std::path::{Path, PathBuf};
use std::process::{Child, ChildStdin, ChildStdout, Command, Stdio};

/// Where the runner finds the PIL image: `$BALLPLATE_PIL_ELF`, else the firmware's own
/// release build folder.
pub fn default_elf() -> PathBuf {
    std::env::var_os("BALLPLATE_PIL_ELF").map_or_else(
        || PathBuf::from("firmware/target/thumbv7em-none-eabihf/release/pil"),
        PathBuf::from,
    )
}

/// The PIL image `name` of a law with an image of its own: `$var`, else beside the presets'
/// image `preset_elf`.
fn image_beside(preset_elf: &Path, var: &str, name: &str) -> PathBuf {
    std::env::var_os(var).map_or_else(|| preset_elf.with_file_name(name), PathBuf::from)
}

/// The learned policy's image: `$BALLPLATE_PIL_POLICY_ELF`, else `pil_policy` beside `pil`.
pub fn policy_elf(preset_elf: &Path) -> PathBuf {
    image_beside(preset_elf, "BALLPLATE_PIL_POLICY_ELF", "pil_policy")
}

/// The constrained MPC's image: `$BALLPLATE_PIL_QP_ELF`, else `pil_qp` beside `pil`.
pub fn qp_elf(preset_elf: &Path) -> PathBuf {
    image_beside(preset_elf, "BALLPLATE_PIL_QP_ELF", "pil_qp")
}

/// The lag-aware MPC's image: `$BALLPLATE_PIL_LAG_ELF`, else `pil_lag` beside `pil`.
pub fn lag_elf(preset_elf: &Path) -> PathBuf {
    image_beside(preset_elf, "BALLPLATE_PIL_LAG_ELF", "pil_lag")
}

/// The nonlinear MPC's image: `$BALLPLATE_PIL_NONLINEAR_ELF`, else `pil_nonlinear` beside `pil`.
pub fn nonlinear_elf(preset_elf: &Path) -> PathBuf {
    image_beside(preset_elf, "BALLPLATE_PIL_NONLINEAR_ELF", "pil_nonlinear")
}

/// Where the PIL image's telemetry (USART1) goes: the file `$BALLPLATE_PIL_TELEMETRY`, or
/// nowhere. The image sends the rig's frames either way; QEMU's `-serial` decides.
fn telemetry_serial() -> String {
    std::env::var_os("BALLPLATE_PIL_TELEMETRY").map_or_else(
        || "none".to_string(),
        |p| format!("file:{}", Path::new(&p).display()),
    )
}

/// The emulated controller.
pub struct PilLoop {
    child: Child,
    to: ChildStdin,
    from: BufReader<ChildStdout>,
    line: String,
    /// The configuration as sent, for a restart.
    config_words: Vec<u32>,
    /// Messages sent after the configuration (a user's controller's gains), for a restart.
    extra: Vec<(char, Vec<u32>)>,
    /// The first failure of the link; every later tick returns the neutral output.
    failure: Option<String>,
    /// What a tick returns once the link has failed: the level plate, nothing seen.
    neutral: TickOutput,
}

impl PilLoop {
    /// Starts QEMU with `elf` and hands it `config`.
    pub fn start(elf: &Path, config: &LoopConfig) -> Result<PilLoop, String> {
        Self::start_with(elf, config, Vec::new())
    }

    /// [`PilLoop::start`] for an image that takes more than the loop configuration: after the
    /// `C` message, and again at every restart, each of `extra` is sent as a message (its
    /// command letter and words, e.g. a user's controller's gains) and must be answered `OK`.
    pub fn start_with(
        elf: &Path,
        config: &LoopConfig,
        extra: Vec<(char, Vec<u32>)>,
    ) -> Result<PilLoop, String> {
        if !elf.is_file() {
            return Err(format!(
                "the PIL image {} does not exist; build it with `cd firmware && cargo build --release --bin {}` or point {} at it",
                elf.display(),
                elf.file_name().and_then(|n| n.to_str()).unwrap_or("pil"),
                match elf.file_name().and_then(|n| n.to_str()) {
                    Some("pil_qp") => "BALLPLATE_PIL_QP_ELF",
                    Some("pil_policy") => "BALLPLATE_PIL_POLICY_ELF",
                    _ => "BALLPLATE_PIL_ELF",
                }
            ));
        }
        let mut child = Command::new("qemu-system-arm")
            .args([
                "-M",
                "netduinoplus2",
                "-nographic",
                "-monitor",
                "none",
                "-serial",
            ])
            .arg(telemetry_serial())
            .args(["-semihosting-config", "enable=on,target=native", "-kernel"])
            .arg(elf)
            .stdin(Stdio::piped())
            .stdout(Stdio::piped())
            .stderr(Stdio::null())
            .spawn()
            .map_err(|e| {
                format!("cannot start qemu-system-arm (apt-get install qemu-system-arm): {e}")
            })?;
        let (Some(to), Some(from)) = (child.stdin.take(), child.stdout.take()) else {
            return Err("qemu-system-arm gave no pipes".into());
        };
        let mut words = vec![0u32; CONFIG_WORDS_MAX];
        let n = encode_config(config, &mut words)
            .ok_or("the configuration does not fit the wire format")?;
        words.truncate(n);
        let mut pil = PilLoop {
            child,
            to,
            from: BufReader::new(from),
            line: String::new(),
            config_words: words,
            extra,
            failure: None,
            neutral: ControlLoop::new(*config).tick(&[], [0.0; 2]),
        };
        pil.configure()?;
        Ok(pil)
    }

    /// Builds the image's control loop from the configuration (power-up state).
    fn configure(&mut self) -> Result<(), String> {
        let words = std::mem::take(&mut self.config_words);
        let sent = self.send('C', &words);
        self.config_words = words;
        sent?;
        match self.reply()?.as_str() {
            "OK" => {}
            other => {
                return Err(format!(
                    "the PIL image refused the configuration: {other:?}"
                ));
            }
        }
        for i in 0..self.extra.len() {
            let (command, words) = self.extra[i].clone();
            self.send(command, &words)?;
            match self.reply()?.as_str() {
                "OK" => {}
                other => {
                    return Err(format!(
                        "the PIL image refused the {command} message: {other:?}"
                    ));
                }
            }
        }
        Ok(())
    }

    fn tick_once(&mut self, raw: &[[f32; 2]], setpoint: [f32; 2]) -> Result<TickOutput, String> {
        let mut words = Vec::with_capacity(3 + 2 * raw.len());
        words.extend([
            setpoint[0].to_bits(),
            setpoint[1].to_bits(),
            raw.len() as u32,
        ]);
        words.extend(raw.iter().flat_map(|s| [s[0].to_bits(), s[1].to_bits()]));
        self.send('T', &words)?;
        let reply = self.reply()?;
        let parsed: Option<Vec<u32>> = reply.strip_prefix("U ").map(|r| {
            r.split(' ')
                .filter_map(|w| u32::from_str_radix(w, 16).ok())
                .collect()
        });
        parsed
            .and_then(|w| <[u32; TICK_WORDS]>::try_from(w).ok())
            .and_then(|w| decode_tick(&w))
            .ok_or_else(|| format!("the PIL image answered {reply:?} to a tick"))
    }

    /// Servo-arm angles for an open-loop controller (a broken link is latched, as for a tick).
    pub fn set_manual_input(&mut self, u: [f32; 2]) {
        if self.failure.is_some() {
            return;
        }
        let result = self
            .send('M', &[u[0].to_bits(), u[1].to_bits()])
            .and_then(|()| self.reply());
        match result {
            Ok(r) if r == "OK" => {}
            Ok(other) => {
                self.failure = Some(format!("the PIL image answered {other:?} to an input"));
            }
            Err(e) => self.failure = Some(e),
        }
    }

    fn send(&mut self, command: char, words: &[u32]) -> Result<(), String> {
        let mut line = String::with_capacity(2 + 9 * words.len());
        line.push(command);
        for w in words {
            let _ = write!(line, " {w:08x}");
        }
        line.push('\n');
        self.to
            .write_all(line.as_bytes())
            .and_then(|()| self.to.flush())
            .map_err(|e| format!("the PIL link broke: {e}"))
    }

    fn reply(&mut self) -> Result<String, String> {
        self.line.clear();
        match self.from.read_line(&mut self.line) {
            Ok(0) => Err("the PIL image stopped".into()),
            Ok(_) => Ok(self.line.trim().to_string()),
            Err(e) => Err(format!("the PIL link broke: {e}")),
        }
    }
}

impl Controller for PilLoop {
    /// The tick on the emulated MCU. A broken link is latched ([`Controller::failure`]) and
    /// the tick then returns the loop's output at power-up (level plate, nothing seen).
    fn tick(&mut self, raw: &[[f32; 2]], setpoint: [f32; 2]) -> TickOutput {
        if self.failure.is_some() {
            return self.neutral;
        }
        match self.tick_once(raw, setpoint) {
            Ok(out) => out,
            Err(e) => {
                self.failure = Some(e);
                self.neutral
            }
        }
    }

    /// A watchdog reset of the board: the image builds its loop from the configuration again.
    fn reset(&mut self) {
        if self.failure.is_none()
            && let Err(e) = self.configure()
        {
            self.failure = Some(e);
        }
    }

    fn failure(&self) -> Option<&str> {
        self.failure.as_deref()
    }
}

impl Drop for PilLoop {
    fn drop(&mut self) {
        let _ = self.to.write_all(b"Q\n");
        let _ = self.to.flush();
        if !matches!(self.child.try_wait(), Ok(Some(_))) {
            std::thread::sleep(std::time::Duration::from_millis(50));
            let _ = self.child.kill();
        }
        let _ = self.child.wait();
    }
}
