//! Shared helpers of the ROS 1 interop tests: a real rosmaster from Debian on a free port
//! ([`Roscore`]) and running ROS command-line tools and rospy scripts against it.
#![allow(dead_code)]

use std::io::{BufRead, BufReader, Read, Write};
use std::net::TcpListener;
use std::path::{Path, PathBuf};
use std::process::{Child, ChildStdin, Command, Output, Stdio};
use std::sync::mpsc::{channel, Receiver, RecvTimeoutError};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use ferrobase::bench::RosMaster;
use ferrobase::ros::xmlrpc;

/// Where Debian's ROS 1 master lives.
pub const ROSMASTER: &str = "/usr/bin/rosmaster";
/// The Python that has ROS's modules (not the `python3` first on PATH).
pub const PYTHON: &str = "/usr/bin/python3";
/// How long [`Roscore::start`] waits for the master to answer.
pub const START_TIMEOUT: Duration = Duration::from_secs(20);
/// How long [`Roscore::run`] / [`Roscore::python`] let a command run.
pub const COMMAND_TIMEOUT: Duration = Duration::from_secs(60);

/// A TCP port nothing listens on right now (bound once and released).
pub fn free_port() -> u16 {
    let l = TcpListener::bind("127.0.0.1:0").expect("binding 127.0.0.1:0");
    l.local_addr().expect("local_addr").port()
}

/// Whether an XML-RPC `getUri` at `uri` answers.
pub fn master_answers(uri: &str) -> bool {
    xmlrpc::call(uri, "getUri", &[xmlrpc::Value::from("/ros_common")], Duration::from_millis(500)).is_ok()
}

/// A running `rosmaster --core` (the library's [`RosMaster`], which `ferrobase bench ros` also
/// starts), with the helpers the tests use; killed on drop.
pub struct Roscore {
    /// Its port.
    pub port: u16,
    /// `http://127.0.0.1:PORT/`.
    pub uri: String,
    master: RosMaster,
}

impl Roscore {
    /// Starts a master on a free port and waits until it answers `getUri`.
    pub fn start() -> Roscore {
        Self::start_on(free_port())
    }

    /// Starts a master on `port` (e.g. the port of a master that was just stopped).
    pub fn start_on(port: u16) -> Roscore {
        let master = RosMaster::start_on(port).unwrap_or_else(|e| panic!("{e}"));
        Roscore { port, uri: master.uri().to_string(), master }
    }

    /// The master's temporary ROS_HOME.
    pub fn home(&self) -> &Path {
        self.master.home()
    }

    /// The master's ROS_LOG_DIR.
    pub fn log_dir(&self) -> PathBuf {
        self.master.home().join("log")
    }

    /// The end of the master's stdout/stderr.
    pub fn log_tail(&self) -> String {
        self.master.log_tail()
    }

    /// Sets what a ROS tool needs to talk to this master: ROS_MASTER_URI, ROS_HOME, ROS_LOG_DIR,
    /// ROS_IP=127.0.0.1 (and removes ROS_HOSTNAME, which would take precedence over ROS_IP).
    pub fn ros_env(&self, cmd: &mut Command) {
        self.master.ros_env(cmd);
    }

    /// Runs `/usr/bin/python3 -c script` with [`Roscore::ros_env`] (at most [`COMMAND_TIMEOUT`]).
    pub fn python(&self, script: &str) -> Output {
        self.run(PYTHON, &["-c", script])
    }

    /// Runs `program args…` with [`Roscore::ros_env`], capturing its output; panics if it runs
    /// longer than [`COMMAND_TIMEOUT`].
    pub fn run(&self, program: &str, args: &[&str]) -> Output {
        let mut cmd = Command::new(program);
        cmd.args(args);
        self.ros_env(&mut cmd);
        run_with_timeout(cmd, COMMAND_TIMEOUT)
    }

    /// Like [`Roscore::run`], returning stdout; panics with stdout and stderr if it fails.
    /// Loads the shipped move_base parameters (launch/params/*.yaml) where move_base.launch
    /// puts them.
    pub fn load_move_base_params(&self) {
        for (file, ns) in [
            ("launch/params/costmap_common_params.yaml", "/move_base/global_costmap"),
            ("launch/params/costmap_common_params.yaml", "/move_base/local_costmap"),
            ("launch/params/global_costmap_params.yaml", "/move_base"),
            ("launch/params/local_costmap_params.yaml", "/move_base"),
            ("launch/params/move_base_params.yaml", "/move_base"),
            ("launch/params/dwa_local_planner_params.yaml", "/move_base"),
        ] {
            self.run_ok("rosparam", &["load", file, ns]);
        }
    }

    pub fn run_ok(&self, program: &str, args: &[&str]) -> String {
        let out = self.run(program, args);
        let stdout = String::from_utf8_lossy(&out.stdout).into_owned();
        assert!(
            out.status.success(),
            "{program} {args:?} failed ({}):\nstdout:\n{stdout}\nstderr:\n{}",
            out.status,
            String::from_utf8_lossy(&out.stderr)
        );
        stdout
    }
}

/// Runs `cmd` with piped output; kills it and panics after `timeout`.
pub fn run_with_timeout(mut cmd: Command, timeout: Duration) -> Output {
    cmd.stdin(Stdio::null()).stdout(Stdio::piped()).stderr(Stdio::piped());
    let mut child = cmd.spawn().unwrap_or_else(|e| panic!("starting {cmd:?}: {e}"));
    let mut out = child.stdout.take().map(|mut s| {
        std::thread::spawn(move || {
            let mut b = Vec::new();
            let _ = s.read_to_end(&mut b);
            b
        })
    });
    let mut err = child.stderr.take().map(|mut s| {
        std::thread::spawn(move || {
            let mut b = Vec::new();
            let _ = s.read_to_end(&mut b);
            b
        })
    });
    let t0 = Instant::now();
    let status = loop {
        match child.try_wait() {
            Ok(Some(s)) => break s,
            Ok(None) if t0.elapsed() > timeout => {
                let _ = child.kill();
                let _ = child.wait();
                let e = err.take().and_then(|h| h.join().ok()).unwrap_or_default();
                panic!("{cmd:?} ran longer than {timeout:?}; stderr:\n{}", String::from_utf8_lossy(&e));
            }
            Ok(None) => std::thread::sleep(Duration::from_millis(20)),
            Err(e) => panic!("waiting for {cmd:?}: {e}"),
        }
    };
    let stdout = out.take().and_then(|h| h.join().ok()).unwrap_or_default();
    let stderr = err.take().and_then(|h| h.join().ok()).unwrap_or_default();
    Output { status, stdout, stderr }
}

/// A child process that gets SIGINT (clean unregistration) and then, after 3 s, SIGKILL when
/// dropped.
pub struct Proc(pub Child);

impl Drop for Proc {
    fn drop(&mut self) {
        let _ = Command::new("kill").args(["-INT", &self.0.id().to_string()]).status();
        let t = Instant::now();
        while t.elapsed() < Duration::from_secs(3) {
            if let Ok(Some(_)) = self.0.try_wait() {
                return;
            }
            std::thread::sleep(Duration::from_millis(50));
        }
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

/// A background peer (a Python script or a ROS tool): stdout lines on a channel, stdin held open
/// (scripts wait on it), stderr kept for failure messages; killed on drop.
pub struct Peer {
    what: String,
    /// The process (tests signal it and wait for it).
    pub child: Child,
    stdin: Option<ChildStdin>,
    lines: Receiver<String>,
    stderr: Arc<Mutex<String>>,
}

impl Peer {
    /// `program args…` with the master's environment.
    pub fn spawn(core: &Roscore, program: &str, args: &[&str], what: &str) -> Peer {
        let mut cmd = Command::new(program);
        cmd.args(args);
        Self::spawn_command(core, cmd, what)
    }

    /// A prepared command with the master's environment.
    pub fn spawn_command(core: &Roscore, mut cmd: Command, what: &str) -> Peer {
        cmd.stdin(Stdio::piped()).stdout(Stdio::piped()).stderr(Stdio::piped());
        core.ros_env(&mut cmd);
        let mut child = cmd.spawn().unwrap_or_else(|e| panic!("starting {what}: {e}"));
        let (tx, lines) = channel();
        let stdout = child.stdout.take().expect("piped stdout");
        std::thread::spawn(move || {
            for line in BufReader::new(stdout).lines() {
                let Ok(line) = line else { break };
                if tx.send(line).is_err() {
                    break;
                }
            }
        });
        let stderr = Arc::new(Mutex::new(String::new()));
        let (mut err, sink) = (child.stderr.take().expect("piped stderr"), stderr.clone());
        std::thread::spawn(move || {
            let mut buf = [0u8; 4096];
            while let Ok(n) = err.read(&mut buf) {
                if n == 0 {
                    break;
                }
                sink.lock().unwrap().push_str(&String::from_utf8_lossy(&buf[..n]));
            }
        });
        let stdin = child.stdin.take();
        Peer { what: what.into(), child, stdin, lines, stderr }
    }

    /// A Python script (`/usr/bin/python3 -c script args…`).
    pub fn python(core: &Roscore, script: &str, args: &[&str], what: &str) -> Peer {
        let mut a = vec!["-c", script];
        a.extend_from_slice(args);
        Self::spawn(core, PYTHON, &a, what)
    }

    /// The next stdout line starting with `prefix` (earlier lines are skipped), within `timeout`.
    pub fn line(&mut self, prefix: &str, timeout: Duration) -> String {
        let deadline = Instant::now() + timeout;
        loop {
            let left = deadline.saturating_duration_since(Instant::now());
            match self.lines.recv_timeout(left) {
                Ok(l) if l.starts_with(prefix) => return l,
                Ok(_) => {}
                Err(RecvTimeoutError::Timeout) => {
                    panic!("{} printed no '{prefix}' line within {timeout:?}; stderr:\n{}", self.what, self.stderr())
                }
                Err(RecvTimeoutError::Disconnected) => {
                    let status = self.child.wait();
                    panic!("{} exited ({status:?}) before printing '{prefix}'; stderr:\n{}", self.what, self.stderr())
                }
            }
        }
    }

    /// The stdout lines printed so far and not yet read.
    pub fn drain(&self) -> Vec<String> {
        self.lines.try_iter().collect()
    }

    /// Writes a line to the peer's stdin.
    pub fn tell(&mut self, line: &str) {
        let stdin = self.stdin.as_mut().expect("stdin is open");
        writeln!(stdin, "{line}")
            .and_then(|_| stdin.flush())
            .unwrap_or_else(|e| panic!("writing to {}: {e}", self.what));
    }

    pub fn stderr(&self) -> String {
        self.stderr.lock().unwrap().clone()
    }
}

impl Drop for Peer {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

/// How long [`run_tool`] lets a tool or client run (a navigation client drives a goal for minutes).
pub const TOOL_TIMEOUT: Duration = Duration::from_secs(300);

/// Runs `program args…` with the master's environment (at most [`TOOL_TIMEOUT`]): whether it
/// succeeded, its stdout and its stderr.
pub fn run_tool(core: &Roscore, program: &str, args: &[&str]) -> (bool, String, String) {
    let mut cmd = Command::new(program);
    cmd.args(args);
    core.ros_env(&mut cmd);
    let out = run_with_timeout(cmd, TOOL_TIMEOUT);
    (
        out.status.success(),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

/// [`run_tool`] with stdout and stderr in one text (stdout first).
pub fn run_tool_merged(core: &Roscore, program: &str, args: &[&str]) -> (bool, String) {
    let (ok, out, err) = run_tool(core, program, args);
    (ok, out + &err)
}

/// Starts `cmd` with the master's environment, its output discarded.
pub fn spawn_silent(core: &Roscore, mut cmd: Command) -> Proc {
    core.ros_env(&mut cmd);
    cmd.stdout(Stdio::null()).stderr(Stdio::null());
    Proc(cmd.spawn().expect("spawn"))
}

/// Starts `cmd` with the master's environment, stdout discarded and stderr kept for
/// [`stderr_of`] (it must not write more than a pipe holds before that).
pub fn spawn_with_stderr(core: &Roscore, mut cmd: Command, what: &str) -> Proc {
    core.ros_env(&mut cmd);
    cmd.stdout(Stdio::null()).stderr(Stdio::piped());
    Proc(cmd.spawn().unwrap_or_else(|e| panic!("starting {what}: {e}")))
}

/// Stops a process started by [`spawn_with_stderr`] with SIGINT and returns what it wrote on
/// stderr (waiting up to 10 s for it to exit, then reading to the end of the pipe).
pub fn stderr_of(p: &mut Proc) -> String {
    let _ = Command::new("kill").args(["-INT", &p.0.id().to_string()]).status();
    let t0 = Instant::now();
    while t0.elapsed() < Duration::from_secs(10) && !matches!(p.0.try_wait(), Ok(Some(_))) {
        std::thread::sleep(Duration::from_millis(20));
    }
    let mut s = String::new();
    if let Some(e) = p.0.stderr.as_mut() {
        let _ = e.read_to_string(&mut s);
    }
    s
}

/// One JSON value (a line a client printed); panics naming the line.
pub fn json(line: &str) -> serde_json::Value {
    serde_json::from_str(line).unwrap_or_else(|e| panic!("{e}: {line}"))
}

/// The numbers of a pose file the fake robot writes (`x y yaw`).
fn pose_numbers(path: &Path) -> Vec<f64> {
    let s = std::fs::read_to_string(path).unwrap_or_default();
    s.split_whitespace().filter_map(|x| x.parse().ok()).collect()
}

/// `(x, y)` of the fake robot's pose file; NaN where it has no value (yet).
pub fn robot_pose(path: &Path) -> (f64, f64) {
    let v = pose_numbers(path);
    (v.first().copied().unwrap_or(f64::NAN), v.get(1).copied().unwrap_or(f64::NAN))
}

/// `(x, y, yaw)` of the fake robot's pose file, once it has all three.
pub fn true_pose(path: &Path) -> Option<(f64, f64, f64)> {
    let v = pose_numbers(path);
    Some((*v.first()?, *v.get(1)?, *v.get(2)?))
}

/// A ferrobase node named `name` on the test's master, on 127.0.0.1.
pub fn start_node(core: &Roscore, name: &str) -> Arc<ferrobase::ros::Node> {
    let args = ferrobase::ros::RosArgs {
        master: Some(core.uri.clone()),
        host: Some("127.0.0.1".into()),
        name: Some(name.into()),
        ..Default::default()
    };
    ferrobase::ros::Node::init(name, &args).unwrap_or_else(|e| panic!("starting the node {name}: {e}"))
}

/// Polls `cond` every 20 ms until it holds; panics after `timeout` naming `what` (built then,
/// so it can show the state that was waited for).
pub fn wait_until(timeout: Duration, what: impl Fn() -> String, mut cond: impl FnMut() -> bool) {
    let t0 = Instant::now();
    while !cond() {
        assert!(t0.elapsed() < timeout, "timed out after {timeout:?} waiting for {}", what());
        std::thread::sleep(Duration::from_millis(20));
    }
}

/// Waits until `rostopic info topic` names every node of `nodes` (as publisher or subscriber,
/// e.g. `/amcl` or the prefix `/record_`); panics with the last answer after `timeout`.
pub fn wait_for_topic(core: &Roscore, topic: &str, nodes: &[&str], timeout: Duration) {
    let info = std::cell::RefCell::new(String::new());
    wait_until(
        timeout,
        || format!("{nodes:?} on {topic}; rostopic info:\n{}", info.borrow()),
        || {
            let now = run_tool(core, "rostopic", &["info", topic]).1;
            let all = nodes.iter().all(|n| now.contains(&format!(" * {n}")));
            *info.borrow_mut() = now;
            all
        },
    );
}
