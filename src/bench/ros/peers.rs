//! The peers of a run: a Debian `rosmaster` of its own ([`RosMaster`], also what the ROS interop
//! tests start), and the rospy children.

use super::*;
use crate::sync::LockExt;

// ---------------------------------------------------------------------------------------------
// The master and the rospy children

/// A Debian `rosmaster --core` (what `roscore` starts, minus rosout) on a port of its own, with a
/// temporary ROS_HOME; killed on drop. The benchmark starts one when no master answers, and the
/// ROS interop tests start theirs with it.
pub struct RosMaster {
    port: u16,
    uri: String,
    child: Child,
    home: tempfile::TempDir,
}

impl RosMaster {
    /// Starts a master on a free port and waits until it answers `getUri` (at most 20 s).
    pub fn start() -> Result<Self, RosBenchError> {
        let port = std::net::TcpListener::bind("127.0.0.1:0")
            .and_then(|l| l.local_addr())
            .map_err(io_err("finding a free port"))?
            .port();
        Self::start_on(port)
    }

    /// Starts a master on `port` (e.g. the port of a master that was just stopped).
    pub fn start_on(port: u16) -> Result<Self, RosBenchError> {
        if !Path::new(ROSMASTER).exists() {
            return Err(RosBenchError::NoRosmaster { reason: "a master had to be started".into() });
        }
        let home = tempfile::Builder::new()
            .prefix("ferrobase-rosmaster")
            .tempdir()
            .map_err(io_err("creating a temporary ROS_HOME"))?;
        let uri = format!("http://127.0.0.1:{port}/");
        let log =
            std::fs::File::create(home.path().join("rosmaster.out")).map_err(io_err("creating the master log"))?;
        let log2 = log.try_clone().map_err(io_err("creating the master log"))?;
        let child = Command::new(ROSMASTER)
            .args(["--core", "-p", &port.to_string()])
            .env("ROS_HOME", home.path())
            .env("ROS_LOG_DIR", home.path().join("log"))
            .env("ROS_MASTER_URI", &uri)
            .env("ROS_IP", "127.0.0.1")
            .env_remove("ROS_HOSTNAME")
            .stdin(Stdio::null())
            .stdout(log)
            .stderr(log2)
            .spawn()
            .map_err(io_err(format!("starting {ROSMASTER}")))?;
        let mut m = RosMaster { port, uri, child, home };
        let client = MasterClient::new(&m.uri, "/ferrobase_rosmaster").with_timeout(Duration::from_millis(500));
        let t0 = Instant::now();
        loop {
            if client.get_uri().is_ok() {
                return Ok(m);
            }
            if let Ok(Some(status)) = m.child.try_wait() {
                let tail = m.log_tail();
                return Err(RosBenchError::MasterStart(format!(
                    "{ROSMASTER} on port {port} exited ({status}) before answering:\n{tail}"
                )));
            }
            if t0.elapsed() > START_TIMEOUT {
                let tail = m.log_tail();
                return Err(RosBenchError::MasterStart(format!(
                    "{ROSMASTER} on port {port} did not answer within {START_TIMEOUT:?}:\n{tail}"
                )));
            }
            std::thread::sleep(Duration::from_millis(100));
        }
    }

    /// Its port.
    pub fn port(&self) -> u16 {
        self.port
    }

    /// `http://127.0.0.1:PORT/`.
    pub fn uri(&self) -> &str {
        &self.uri
    }

    /// Its temporary ROS_HOME (ROS_LOG_DIR is `log/` there).
    pub fn home(&self) -> &Path {
        self.home.path()
    }

    /// The last 4000 bytes of its stdout and stderr.
    pub fn log_tail(&self) -> String {
        let s = std::fs::read_to_string(self.home.path().join("rosmaster.out")).unwrap_or_default();
        let start = s.len().saturating_sub(4000);
        let start = (start..s.len()).find(|&i| s.is_char_boundary(i)).unwrap_or(s.len());
        s[start..].to_string()
    }

    /// Sets what a ROS tool needs to talk to this master: ROS_MASTER_URI, ROS_HOME, ROS_LOG_DIR,
    /// ROS_IP=127.0.0.1 (and removes ROS_HOSTNAME, which would take precedence, and
    /// ROS_NAMESPACE).
    pub fn ros_env(&self, cmd: &mut Command) {
        cmd.env("ROS_MASTER_URI", &self.uri)
            .env("ROS_HOME", self.home.path())
            .env("ROS_LOG_DIR", self.home.path().join("log"))
            .env("ROS_IP", "127.0.0.1")
            .env_remove("ROS_HOSTNAME")
            .env_remove("ROS_NAMESPACE");
    }
}

impl Drop for RosMaster {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

/// How the rospy children reach the master.
pub(in crate::bench) struct ChildEnv {
    pub(in crate::bench) master_uri: String,
    pub(in crate::bench) home: PathBuf,
    pub(in crate::bench) loopback: bool,
}

impl ChildEnv {
    pub(in crate::bench) fn apply(&self, cmd: &mut Command) {
        cmd.env("ROS_MASTER_URI", &self.master_uri)
            .env("ROS_HOME", &self.home)
            .env("ROS_LOG_DIR", self.home.join("log"))
            .env("PYTHONUNBUFFERED", "1");
        if self.loopback {
            cmd.env("ROS_IP", "127.0.0.1").env_remove("ROS_HOSTNAME");
        }
    }
}

/// A `/usr/bin/python3` child speaking lines on stdin/stdout; JSON receipt lines go to an
/// [`Inbox`], other lines to [`PyChild::line`]. Closing stdin ends it (killed after 3 s).
pub(in crate::bench) struct PyChild {
    what: String,
    child: Child,
    stdin: Option<ChildStdin>,
    lines: Receiver<String>,
    stderr: Arc<Mutex<String>>,
}

impl PyChild {
    pub(in crate::bench) fn spawn(
        what: &str,
        script: &Path,
        args: &[String],
        env: &ChildEnv,
        inbox: Option<Arc<Inbox>>,
    ) -> Result<Self, RosBenchError> {
        let mut cmd = Command::new(PYTHON);
        cmd.arg(script).args(args).stdin(Stdio::piped()).stdout(Stdio::piped()).stderr(Stdio::piped());
        env.apply(&mut cmd);
        let mut child = cmd.spawn().map_err(io_err(format!("starting {PYTHON} {}", script.display())))?;
        let stdin = child.stdin.take();
        let (tx, lines) = channel();
        if let Some(out) = child.stdout.take() {
            std::thread::spawn(move || {
                for line in BufReader::new(out).lines() {
                    let Ok(line) = line else { break };
                    if let (Some(inbox), true) = (&inbox, line.starts_with("{\"topic\"")) {
                        if let Ok(r) = serde_json::from_str::<Receipt>(&line) {
                            inbox.push(r);
                            continue;
                        }
                    }
                    if tx.send(line).is_err() {
                        break;
                    }
                }
            });
        }
        let stderr = Arc::new(Mutex::new(String::new()));
        if let Some(mut err) = child.stderr.take() {
            let buf = stderr.clone();
            std::thread::spawn(move || {
                let mut chunk = [0u8; 4096];
                while let Ok(n) = err.read(&mut chunk) {
                    if n == 0 {
                        break;
                    }
                    let mut b = buf.locked();
                    b.push_str(&String::from_utf8_lossy(&chunk[..n]));
                    if b.len() > 16_000 {
                        let cut = b.len() - 8_000;
                        let cut = (cut..b.len()).find(|&i| b.is_char_boundary(i)).unwrap_or(b.len());
                        b.drain(..cut);
                    }
                }
            });
        }
        Ok(Self { what: what.into(), child, stdin, lines, stderr })
    }

    pub(in crate::bench) fn failure(&mut self, doing: &str) -> RosBenchError {
        std::thread::sleep(Duration::from_millis(200));
        let status = match self.child.try_wait() {
            Ok(Some(s)) => format!("exited ({s})"),
            _ => "still running".into(),
        };
        let err = self.stderr.locked().clone();
        let hint = if err.contains("ModuleNotFoundError") || err.contains("ImportError") {
            "\n(rospy or a message package is missing: run scripts/setup.sh)"
        } else {
            ""
        };
        RosBenchError::Child(format!("the {} {status} while {doing}; its stderr:\n{err}{hint}", self.what))
    }

    /// The next stdout line that is not a receipt, `None` if none came within `timeout`; an
    /// error once the child has closed its stdout.
    pub(in crate::bench) fn poll_line(
        &mut self,
        timeout: Duration,
        doing: &str,
    ) -> Result<Option<String>, RosBenchError> {
        match self.lines.recv_timeout(timeout) {
            Ok(l) => Ok(Some(l)),
            Err(RecvTimeoutError::Timeout) => Ok(None),
            Err(RecvTimeoutError::Disconnected) => Err(self.failure(doing)),
        }
    }

    /// The next stdout line that is not a receipt.
    pub(in crate::bench) fn line(&mut self, timeout: Duration, doing: &str) -> Result<String, RosBenchError> {
        match self.lines.recv_timeout(timeout) {
            Ok(l) => Ok(l),
            Err(RecvTimeoutError::Timeout | RecvTimeoutError::Disconnected) => Err(self.failure(doing)),
        }
    }

    pub(super) fn expect_ready(&mut self) -> Result<(), RosBenchError> {
        loop {
            if self.line(START_TIMEOUT, "starting")?.trim() == "ready" {
                return Ok(());
            }
        }
    }

    /// Sends a command line and returns its one-line JSON answer.
    pub(in crate::bench) fn command(
        &mut self,
        cmd: &str,
        timeout: Duration,
    ) -> Result<serde_json::Value, RosBenchError> {
        let sent = self.stdin.as_mut().map(|s| writeln!(s, "{cmd}").and_then(|_| s.flush()));
        if !matches!(sent, Some(Ok(()))) {
            return Err(self.failure(&format!("taking the command '{cmd}'")));
        }
        let line = self.line(timeout, &format!("running '{cmd}'"))?;
        serde_json::from_str(&line)
            .map_err(|e| RosBenchError::Child(format!("the {} answered '{cmd}' with '{line}': {e}", self.what)))
    }
}

impl Drop for PyChild {
    fn drop(&mut self) {
        self.stdin.take();
        let t0 = Instant::now();
        while t0.elapsed() < Duration::from_secs(3) {
            if let Ok(Some(_)) = self.child.try_wait() {
                return;
            }
            std::thread::sleep(Duration::from_millis(20));
        }
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

/// Unregisters a ferrobase node on drop.
pub(super) struct NodeGuard(pub(super) Arc<Node>);

impl Drop for NodeGuard {
    fn drop(&mut self) {
        self.0.shutdown();
    }
}

pub(super) fn sent_of(v: &serde_json::Value, what: &str) -> Result<usize, RosBenchError> {
    v.get("sent")
        .and_then(serde_json::Value::as_u64)
        .map(|n| n as usize)
        .ok_or_else(|| RosBenchError::Child(format!("the rospy publisher answered {what} with {v}")))
}

pub(super) fn ratio(a: f64, b: f64) -> f64 {
    a / b
}
