//! The sweep's iceoryx2 domain: a prefix of its own, the coordinator's
//! node, and the request-response service with the coordinator as the
//! only server (DESIGN.md section 12).
//!
//! Settings (iceoryx2 0.10; those the worker shares are in
//! `hapf_ipc::transport`):
//! - config: `Config::default()` (no config file lookup, so no notice on
//!   stderr) with this user's root folder `/tmp/hapf-<uid>/` (so several
//!   users can run on one host) and `global.prefix = hapf_<pid>_<random>_`,
//!   unique per sweep and process, so two sweeps on one host never share a
//!   service;
//! - service `hapf-sweep`: `request_response::<[u8], [u8]>()`,
//!   `max_servers(1)`, `max_clients`/`max_nodes` = 4·N + 16 (dead workers
//!   hold a slot until they are cleaned up), safe overflow off for
//!   requests and responses (nothing is ever silently overwritten);
//! - ports: `initial_max_slice_len(64 KiB)` and
//!   `AllocationStrategy::PowerOfTwo`, so any message size fits; the
//!   server discards a response that a client cannot take (a dead client)
//!   rather than block the coordinator;
//! - every file of the domain is private to this user: the node's
//!   creation leaves iceoryx2's global management segment 0666, so group
//!   and other access are taken away right after it, and again once the
//!   service and its server exist, before any worker is started
//!   ([`make_private`]);
//! - stale files of earlier sweeps whose coordinator died (prefix
//!   `hapf_<pid>_…` with no live process `pid`) are removed at start, by
//!   listing that prefix's nodes and removing the dead ones' resources.
//!   Only this user's files are considered: /dev/shm is shared by every
//!   user of the host, and root could otherwise remove other users' files.

use hapf_proto::wire::MAX_MESSAGE_BYTES;
use hapf_ipc::transport::{domain_config, ipc_dir, make_private, new_prefix, owned_by_me, prefix_pid, INITIAL_SLICE_LEN, PREFIX_HEAD};
use iceoryx2::node::NodeView;
use iceoryx2::port::server::Server;
use iceoryx2::prelude::*;
use std::collections::BTreeSet;
use std::path::Path;

pub use hapf_ipc::transport::SERVICE_NAME;

type WireServer = Server<ipc::Service, [u8], (), [u8], ()>;

/// The coordinator's side of the domain.
pub struct Domain {
    pub prefix: String,
    pub cfg: Config,
    pub node: Node<ipc::Service>,
    server: WireServer,
}

fn err<E: std::fmt::Debug>(what: &'static str) -> impl Fn(E) -> String {
    move |e| format!("iceoryx2 {what}: {e:?}")
}

impl Domain {
    /// Creates the domain for `workers` workers.
    pub fn create(workers: usize) -> Result<Domain, String> {
        let prefix = new_prefix();
        let cfg = domain_config(&prefix)?;
        let node = NodeBuilder::new()
            .name(&NodeName::new("hapf-coordinator").map_err(err("node name"))?)
            .config(&cfg)
            .create::<ipc::Service>()
            .map_err(err("node"))?;
        let private = || make_private(&prefix, &ipc_dir()).map_err(|e| format!("cannot make the iceoryx2 files of {prefix} private: {e}"));
        private()?;
        let slots = 4 * workers + 16;
        let service = node
            .service_builder(&ServiceName::new(SERVICE_NAME).map_err(err("service name"))?)
            .request_response::<[u8], [u8]>()
            .max_servers(1)
            .max_clients(slots)
            .max_nodes(slots + 1)
            .enable_safe_overflow_for_requests(false)
            .enable_safe_overflow_for_responses(false)
            .create()
            .map_err(err("service"))?;
        let server = service
            .server_builder()
            .initial_max_slice_len(INITIAL_SLICE_LEN)
            .allocation_strategy(AllocationStrategy::PowerOfTwo)
            .backpressure_strategy(BackpressureStrategy::DiscardData)
            .create()
            .map_err(err("server"))?;
        private()?;
        Ok(Domain { prefix, cfg, node, server })
    }

    /// Answers every waiting request with `handler(bytes)`. Returns how many
    /// were answered. A response that cannot be delivered (its client died)
    /// is dropped: the worker's death is noticed separately.
    pub fn serve_pending<E>(&self, mut handler: impl FnMut(&[u8]) -> Result<Vec<u8>, E>) -> Result<usize, E> {
        let mut n = 0;
        loop {
            let active = match self.server.receive() {
                Ok(Some(a)) => a,
                Ok(None) => return Ok(n),
                Err(_) => return Ok(n),
            };
            let payload = active.payload();
            let reply = if payload.len() > MAX_MESSAGE_BYTES { handler(&[])? } else { handler(payload)? };
            if let Ok(resp) = active.loan_slice_uninit(reply.len()) {
                let _ = resp.write_from_slice(&reply).send();
            }
            n += 1;
        }
    }

    /// Ends the domain: the server, then the node, then whatever files of
    /// this prefix iceoryx2 leaves behind once no node of it is alive.
    pub fn close(self) {
        let Domain { prefix, cfg, node, server } = self;
        drop(server);
        drop(node);
        remove_if_unused(&prefix, &cfg);
    }

    /// The ids of this domain's dead nodes. Their stale resources are
    /// removed on the way, so their client slots are freed.
    pub fn dead_nodes(&self) -> Vec<String> {
        dead_nodes_of(&self.cfg)
    }
}

/// Lists a domain's dead nodes, cleaning up after each.
fn dead_nodes_of(cfg: &Config) -> Vec<String> {
    let mut dead = Vec::new();
    let _ = Node::<ipc::Service>::list(cfg, |state| {
        if let NodeState::Dead(view) = state {
            dead.push(view.id().to_string());
            let _ = view.try_remove_stale_resources();
        }
        CallbackProgression::Continue
    });
    dead
}

/// Prefixes of hapf domains that appear, in files of this user, in the
/// iceoryx2 folders and in /dev/shm, as `hapf_<pid>_<salt>_`.
fn hapf_prefixes(roots: &[&Path]) -> BTreeSet<String> {
    let mut out = BTreeSet::new();
    let mut visit = |name: &str, path: &Path| {
        if let Some(rest) = name.strip_prefix(PREFIX_HEAD).filter(|_| owned_by_me(path)) {
            let mut parts = rest.splitn(3, '_');
            if let (Some(pid), Some(salt), Some(_)) = (parts.next(), parts.next(), parts.next()) {
                if pid.chars().all(|c| c.is_ascii_digit()) && salt.len() == 8 && salt.chars().all(|c| c.is_ascii_hexdigit()) {
                    out.insert(format!("{PREFIX_HEAD}{pid}_{salt}_"));
                }
            }
        }
    };
    for root in roots {
        walk(root, 3, &mut visit);
    }
    out
}

fn walk(dir: &Path, depth: usize, visit: &mut impl FnMut(&str, &Path)) {
    let Ok(entries) = std::fs::read_dir(dir) else { return };
    for e in entries.flatten() {
        let name = e.file_name().to_string_lossy().to_string();
        visit(&name, &e.path());
        if depth > 0 && e.file_type().is_ok_and(|t| t.is_dir()) {
            walk(&e.path(), depth - 1, visit);
        }
    }
}

/// Where iceoryx2 keeps hapf's files: this user's root folder and /dev/shm.
fn roots() -> Vec<std::path::PathBuf> {
    vec![ipc_dir(), std::path::PathBuf::from("/dev/shm")]
}

/// Removes every file of `prefix` once no node of the domain is alive
/// (dead ones are cleaned up first).
fn remove_if_unused(prefix: &str, cfg: &Config) -> usize {
    let dead = dead_nodes_of(cfg).len();
    let mut alive = false;
    let _ = Node::<ipc::Service>::list(cfg, |state| {
        alive |= matches!(state, NodeState::Alive(_));
        CallbackProgression::Continue
    });
    if !alive {
        for root in roots() {
            let _ = remove_files_with_prefix(&root, prefix, 3);
        }
    }
    dead
}

/// Removes this user's files named `prefix…` under `dir`, and the folders
/// that this leaves empty. Returns whether anything was removed.
fn remove_files_with_prefix(dir: &Path, prefix: &str, depth: usize) -> bool {
    let Ok(entries) = std::fs::read_dir(dir) else { return false };
    let mut removed = false;
    for e in entries.flatten() {
        let is_dir = e.file_type().is_ok_and(|t| t.is_dir());
        if is_dir && depth > 0 {
            if remove_files_with_prefix(&e.path(), prefix, depth - 1) {
                removed = true;
                // Fails, harmlessly, unless the folder is now empty.
                let _ = std::fs::remove_dir(e.path());
            }
        } else if !is_dir && e.file_name().to_string_lossy().starts_with(prefix) && owned_by_me(&e.path()) {
            removed |= std::fs::remove_file(e.path()).is_ok();
        }
    }
    removed
}

fn process_alive(pid: u32) -> bool {
    Path::new(&format!("/proc/{pid}")).exists()
}

/// Removes what crashed earlier sweeps left behind: for every hapf prefix
/// whose coordinator process is gone, the resources of its dead nodes and,
/// once none of its nodes is alive, every file of that prefix.
/// Returns the number of nodes cleaned up.
pub fn clean_stale_sweeps() -> usize {
    let roots = roots();
    let roots: Vec<&Path> = roots.iter().map(|p| p.as_path()).collect();
    let mut cleaned = 0;
    for prefix in hapf_prefixes(&roots) {
        let Some(pid) = prefix_pid(&prefix) else { continue };
        if pid == std::process::id() || process_alive(pid) {
            continue;
        }
        if let Ok(cfg) = domain_config(&prefix) {
            cleaned += remove_if_unused(&prefix, &cfg);
        }
    }
    cleaned
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hapf_prefixes_are_found_in_file_names() {
        let dir = std::env::temp_dir().join(format!("hapf-prefix-test-{}", std::process::id()));
        std::fs::create_dir_all(dir.join("nodes")).unwrap();
        std::fs::write(dir.join("nodes").join("hapf_123_0badcafe_1234.node_monitor"), b"").unwrap();
        std::fs::write(dir.join("iox2_other"), b"").unwrap();
        std::fs::write(dir.join("hapf_x_0badcafe_junk"), b"").unwrap();
        let found = hapf_prefixes(&[dir.as_path()]);
        assert_eq!(found.into_iter().collect::<Vec<_>>(), vec!["hapf_123_0badcafe_".to_string()]);
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn another_users_files_are_neither_listed_nor_removed() {
        if hapf_ipc::transport::my_uid() != 0 {
            eprintln!("skipped: only root can give a file to another user");
            return;
        }
        let dir = std::env::temp_dir().join(format!("hapf-owner-test-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let theirs = dir.join("hapf_123_0badcafe_theirs.data");
        std::fs::write(&theirs, b"").unwrap();
        std::os::unix::fs::chown(&theirs, Some(65534), Some(65534)).unwrap();
        let mine = dir.join("hapf_124_0badcafe_mine.data");
        std::fs::write(&mine, b"").unwrap();
        let found = hapf_prefixes(&[dir.as_path()]);
        assert_eq!(found.into_iter().collect::<Vec<_>>(), vec!["hapf_124_0badcafe_".to_string()]);
        assert!(!remove_files_with_prefix(&dir, "hapf_123_0badcafe_", 0), "another user's file was removed");
        assert!(theirs.exists());
        assert!(remove_files_with_prefix(&dir, "hapf_124_0badcafe_", 0) && !mine.exists());
        let _ = std::fs::remove_dir_all(&dir);
    }
}
