//! The worker process: it pulls jobs from the coordinator over iceoryx2 and
//! pushes results back ([`job_loop`]), with the iceoryx2 settings that it
//! shares with the coordinator ([`transport`]).

pub mod job_loop;
pub mod transport;
