//! The worker process: it pulls jobs from the coordinator over iceoryx2 and
//! pushes results back ([`job_loop`]). The iceoryx2 settings and the command
//! line it shares with the coordinator are in the `hapf-ipc` crate.

pub mod job_loop;
