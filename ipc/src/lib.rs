//! hapf-ipc: what the coordinator and its worker processes must agree on to
//! talk, and nothing else: the iceoryx2 settings ([`transport`]: the
//! per-user root folder, the per-sweep prefix, the service name, port
//! sizes, file permissions) and the worker's command line ([`args`]). The
//! messages themselves are `hapf_proto::wire`.
//!
//! It must not plan, read a user's file, or depend on the worker crate: the
//! coordinator uses it without pulling in the algorithms (issue 18).

pub mod args;
pub mod transport;
