//! The worker's command line: what `coordinator run` starts each worker
//! process with ([`WorkerArgs::to_args`]) and what the worker parses
//! ([`parse_args`]), in one place, so the two sides cannot disagree on a
//! flag. The flags name the sweep's iceoryx2 domain ([`crate::transport`]),
//! the worker's id and rayon threads, its parent, and its heartbeat period.

use std::time::Duration;

/// What the worker was told on its command line.
#[derive(Debug, Clone, PartialEq)]
pub struct WorkerArgs {
    /// The per-sweep iceoryx2 prefix (one domain per sweep).
    pub prefix: String,
    /// The coordinator's service name.
    pub service: String,
    /// The id the coordinator gave this worker.
    pub worker_id: u32,
    /// The size of this worker's rayon pool.
    pub threads: usize,
    /// The coordinator's pid: the worker exits when its parent is no longer it.
    pub coordinator_pid: Option<u32>,
    /// Test hook: send this many malformed requests and exit.
    pub garbage: usize,
    /// Timing mode: send this many heartbeats, print latencies, exit.
    pub ping: usize,
    /// How often to send a heartbeat while a job runs.
    pub heartbeat: Duration,
}

/// The heartbeat period when the coordinator names none.
pub const DEFAULT_HEARTBEAT: Duration = Duration::from_secs(6);

pub const HELP: &str = "\
worker: a hapf sweep worker. Started by `coordinator run`, not by users.

usage: worker --prefix PREFIX --service NAME [--worker-id K] [--threads T]
              [--coordinator-pid PID] [--heartbeat-ms MS] [--garbage N] [--ping N]

  --prefix PREFIX        the sweep's iceoryx2 prefix (one domain per sweep)
  --service NAME         the coordinator's request-response service
  --worker-id K          the id the coordinator gave this worker (default 0)
  --threads T            rayon threads for this worker (default 1)
  --coordinator-pid PID  exit when the parent process is no longer PID
  --heartbeat-ms MS      send a heartbeat every MS ms while a job runs (default 6000)
  --garbage N            test hook: send N malformed requests, then exit
  --ping N               timing mode: N heartbeats, print round-trip percentiles

environment: HAPF_TEST_JOB_DELAY_MS=n sleeps n ms before each job (test hook);
IOX2_LOG_LEVEL sets iceoryx2's log level (default: error);
HAPF_IPC_DIR is the folder of the iceoryx2 files (default /tmp/hapf-<uid>).
";

impl WorkerArgs {
    /// The command line that [`parse_args`] reads back as `self` (the test
    /// hooks `--garbage` and `--ping` only when set).
    pub fn to_args(&self) -> Vec<String> {
        let mut out: Vec<String> = vec![
            "--prefix".into(),
            self.prefix.clone(),
            "--service".into(),
            self.service.clone(),
            "--worker-id".into(),
            self.worker_id.to_string(),
            "--threads".into(),
            self.threads.to_string(),
            "--heartbeat-ms".into(),
            self.heartbeat.as_millis().max(1).to_string(),
        ];
        if let Some(pid) = self.coordinator_pid {
            out.extend(["--coordinator-pid".into(), pid.to_string()]);
        }
        for (flag, n) in [("--garbage", self.garbage), ("--ping", self.ping)] {
            if n > 0 {
                out.extend([flag.into(), n.to_string()]);
            }
        }
        out
    }
}

/// The outcome of parsing the command line.
#[derive(Debug, Clone, PartialEq)]
pub enum Parsed {
    Run(WorkerArgs),
    Help,
}

/// Parses the worker's arguments (without the program name).
pub fn parse_args<I: IntoIterator<Item = String>>(args: I) -> Result<Parsed, String> {
    let mut it = args.into_iter();
    let (mut prefix, mut service) = (None, None);
    let mut a = WorkerArgs { prefix: String::new(), service: String::new(), worker_id: 0, threads: 1, coordinator_pid: None, garbage: 0, ping: 0, heartbeat: DEFAULT_HEARTBEAT };
    while let Some(flag) = it.next() {
        if flag == "--help" || flag == "-h" {
            return Ok(Parsed::Help);
        }
        let value = it.next().ok_or_else(|| format!("{flag} needs a value"))?;
        let number = |v: &str| v.parse::<u64>().map_err(|_| format!("{flag}: `{v}` is not a whole number"));
        match flag.as_str() {
            "--prefix" => prefix = Some(value),
            "--service" => service = Some(value),
            "--worker-id" => a.worker_id = u32::try_from(number(&value)?).map_err(|_| format!("{flag}: too large"))?,
            "--threads" => a.threads = number(&value)?.max(1) as usize,
            "--coordinator-pid" => a.coordinator_pid = Some(u32::try_from(number(&value)?).map_err(|_| format!("{flag}: too large"))?),
            "--garbage" => a.garbage = number(&value)? as usize,
            "--ping" => a.ping = number(&value)? as usize,
            "--heartbeat-ms" => a.heartbeat = Duration::from_millis(number(&value)?.max(1)),
            _ => return Err(format!("unknown option `{flag}` (see --help)")),
        }
    }
    a.prefix = prefix.ok_or("--prefix is required (see --help)")?;
    a.service = service.ok_or("--service is required (see --help)")?;
    Ok(Parsed::Run(a))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn s(v: &[&str]) -> Vec<String> {
        v.iter().map(|x| x.to_string()).collect()
    }

    #[test]
    fn arguments_parse_and_reject() {
        let p = parse_args(s(&["--prefix", "p_", "--service", "svc", "--worker-id", "3", "--threads", "2"])).unwrap();
        assert_eq!(
            p,
            Parsed::Run(WorkerArgs { prefix: "p_".into(), service: "svc".into(), worker_id: 3, threads: 2, coordinator_pid: None, garbage: 0, ping: 0, heartbeat: DEFAULT_HEARTBEAT })
        );
        assert_eq!(parse_args(s(&["--help"])).unwrap(), Parsed::Help);
        assert!(parse_args(s(&["--prefix", "p"])).is_err(), "service is required");
        assert!(parse_args(s(&["--prefix", "p", "--service", "s", "--threads", "x"])).is_err());
        assert!(parse_args(s(&["--prefix", "p", "--service", "s", "--bogus", "1"])).is_err());
        assert!(parse_args(s(&["--prefix"])).is_err());
    }

    #[test]
    fn the_coordinators_command_line_parses_back_to_the_same_arguments() {
        let a = WorkerArgs {
            prefix: "hapf_1_0badcafe_".into(),
            service: "hapf-sweep".into(),
            worker_id: 7,
            threads: 3,
            coordinator_pid: Some(4242),
            garbage: 0,
            ping: 5,
            heartbeat: Duration::from_millis(1500),
        };
        assert_eq!(parse_args(a.to_args()).unwrap(), Parsed::Run(a.clone()));
        let none = WorkerArgs { coordinator_pid: None, ping: 0, garbage: 2, ..a };
        assert_eq!(parse_args(none.to_args()).unwrap(), Parsed::Run(none));
    }
}
