//! The worker process: it pulls jobs from the coordinator over iceoryx2 and
//! pushes results back ([`job_loop`]).

pub mod job_loop;
