//! Processor in the loop: the firmware's tick on an emulated Cortex-M4F, in lock-step with the
//! twin. The `pil` image of `firmware/` runs under `qemu-system-arm -M netduinoplus2`; each
//! control period the runner sends it the period's raw panel samples and the set-point over
//! semihosting and gets the tick's output back (protocol in `firmware/src/bin/pil.rs`). Floats
//! cross as their bits, so a PIL run can be compared with a SIL run bit for bit.

use ballplate_control::wire::{CONFIG_WORDS_MAX, TICK_WORDS, decode_tick, encode_config};
use ballplate_control::{LoopConfig, TickOutput};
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
}

impl PilLoop {
    /// Starts QEMU with `elf` and hands it `config`.
    pub fn start(elf: &Path, config: &LoopConfig) -> Result<PilLoop, String> {
        if !elf.is_file() {
            return Err(format!(
                "the PIL image {} does not exist; build it with `cd firmware && cargo build --release --bin pil` or point BALLPLATE_PIL_ELF at it",
                elf.display()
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
        let mut pil = PilLoop {
            child,
            to,
            from: BufReader::new(from),
            line: String::new(),
        };
        let mut words = vec![0u32; CONFIG_WORDS_MAX];
        let n = encode_config(config, &mut words)
            .ok_or("the configuration does not fit the wire format")?;
        pil.send('C', &words[..n])?;
        match pil.reply()?.as_str() {
            "OK" => Ok(pil),
            other => Err(format!(
                "the PIL image refused the configuration: {other:?}"
            )),
        }
    }

    /// One control period on the emulated MCU.
    pub fn tick(&mut self, raw: &[[f32; 2]], setpoint: [f32; 2]) -> Result<TickOutput, String> {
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

    /// Servo-arm angles for an open-loop controller.
    pub fn set_manual_input(&mut self, u: [f32; 2]) -> Result<(), String> {
        self.send('M', &[u[0].to_bits(), u[1].to_bits()])?;
        match self.reply()?.as_str() {
            "OK" => Ok(()),
            other => Err(format!("the PIL image answered {other:?} to an input")),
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
