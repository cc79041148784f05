//! The iceoryx2 settings that the coordinator and its workers must agree
//! on (DESIGN.md section 12), in one place: the per-user root folder, the
//! per-sweep prefix, the service name and the port sizes. The coordinator's
//! `service::domain` and the worker's `service::job_loop` both build their
//! configuration with [`domain_config`].
//!
//! Why a per-user root: iceoryx2 0.10 keeps its node and service files
//! under one root folder, `/tmp/iceoryx2/` by default, which the first
//! user to run creates `drwxr-x---` as their own. Every other user on the
//! host then fails to create a node (`InternalError`). So each user gets
//! their own root, `/tmp/hapf-<uid>/` (mode 0700, checked to be a real
//! folder of theirs, not a symlink or another user's), or `$HAPF_IPC_DIR`
//! when set. Not `$XDG_RUNTIME_DIR`: logind deletes it when the user's last
//! session ends, under a sweep still running, and a batch job may inherit
//! one that does not exist on its node.
//!
//! What else is shared between users: the shared-memory segments, which are
//! named `/dev/shm/<prefix>…` in one namespace for the whole host. The
//! prefix `hapf_<pid>_<salt>_` is unique per sweep, so names never collide,
//! and the coordinator's stale-file cleanup only looks at files that the
//! user owns ([`owned_by_me`]), so one user (root included) never removes
//! another user's segments.
//!
//! Every file of a sweep is private to its user (mode 0600, folders 0700):
//! iceoryx2 0.10 creates each shared-memory segment 0600 except one, the
//! 16-byte global management segment `/dev/shm/<prefix>node.<version>.global_mgmt`
//! (a node counter, created by the domain's first node), which it opens
//! with `enable_global_access(true)` and `fchmod`s to 0666, a fixed
//! permission in `GlobalManagementSegment::open_or_create`
//! (iceoryx2/src/node/global_management_segment.rs) that no config field
//! or umask changes. [`make_private`] takes group and other access away
//! from every file of the prefix right after the coordinator's node is
//! created (before any worker exists); every later node of the domain is
//! the same user's and opens it as it is. iceoryx2 also gives each node's
//! folder under the root a fixed 0750 (`DIR_PERMISSIONS` in iceoryx2-cal;
//! no umask trims it), so each worker calls [`make_private`] too, once its
//! node and client exist. (The root itself is 0700, so no one else could
//! enter those folders anyway.)
//!
//! The configuration is `Config::default()` rather than a clone of
//! `Config::global_config()`: the global one looks up config files and
//! prints a notice when there is none, and hapf sets every field it needs.

use iceoryx2::prelude::{set_log_level_from_env_or, Config, FileName, LogLevel, Path as IoxPath, SemanticString};
use std::os::unix::fs::{DirBuilderExt, MetadataExt};
use std::path::{Path, PathBuf};

/// The name of the one service of a sweep's domain.
pub const SERVICE_NAME: &str = "hapf-sweep";

/// Every hapf prefix starts with this.
pub const PREFIX_HEAD: &str = "hapf_";

/// The first slice size of every port; larger messages grow it by powers of two.
pub const INITIAL_SLICE_LEN: usize = 64 * 1024;

/// Environment variable naming the folder for hapf's iceoryx2 files,
/// instead of `/tmp/hapf-<uid>/`.
pub const IPC_DIR_ENV: &str = "HAPF_IPC_DIR";

/// Sets iceoryx2's log level from IOX2_LOG_LEVEL, default error, so that
/// neither side prints iceoryx2's informational notices.
pub fn quiet_iceoryx_logs() {
    set_log_level_from_env_or(LogLevel::Error);
}

/// The effective user id of this process.
pub fn my_uid() -> u32 {
    // SAFETY: geteuid has no preconditions and cannot fail.
    unsafe { libc::geteuid() }
}

/// This user's default iceoryx2 root: `/tmp/hapf-<uid>/`.
pub fn default_ipc_dir(uid: u32) -> PathBuf {
    PathBuf::from(format!("/tmp/hapf-{uid}"))
}

/// The folder for this user's iceoryx2 files: `$HAPF_IPC_DIR`, else
/// `/tmp/hapf-<uid>/`. Not created; see [`ipc_root`].
pub fn ipc_dir() -> PathBuf {
    match std::env::var_os(IPC_DIR_ENV) {
        Some(d) if !d.is_empty() => PathBuf::from(d),
        _ => default_ipc_dir(my_uid()),
    }
}

/// Checks that `dir` may hold user `uid`'s iceoryx2 files: a folder (not
/// a symlink to one), owned by `uid`, that no one else can write to. It is
/// not changed: `$HAPF_IPC_DIR` may name a folder the user keeps as it is.
pub fn check_private_dir(dir: &Path, uid: u32) -> Result<(), String> {
    let shown = dir.display();
    let meta = std::fs::symlink_metadata(dir).map_err(|e| format!("cannot inspect {shown}: {e}"))?;
    if !meta.file_type().is_dir() {
        return Err(format!("{shown} is not a folder (a symlink or a file is not accepted); remove it or set {IPC_DIR_ENV}"));
    }
    if meta.uid() != uid {
        return Err(format!(
            "{shown} belongs to uid {}, not to you (uid {uid}); remove it or set {IPC_DIR_ENV} to a folder of yours",
            meta.uid()
        ));
    }
    if meta.mode() & 0o022 != 0 {
        return Err(format!("{shown} can be written by other users (mode {:o}); `chmod go-w` it or set {IPC_DIR_ENV}", meta.mode() & 0o777));
    }
    Ok(())
}

/// Creates (mode 0700) and checks this user's iceoryx2 root folder, and
/// returns it.
pub fn ipc_root() -> Result<PathBuf, String> {
    let dir = ipc_dir();
    match std::fs::DirBuilder::new().mode(0o700).create(&dir) {
        Ok(()) => {}
        Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => {}
        Err(e) => return Err(format!("cannot create the iceoryx2 folder {}: {e}", dir.display())),
    }
    check_private_dir(&dir, my_uid())?;
    Ok(dir)
}

/// Whether the file at `path` belongs to this user (false when it cannot be read).
pub fn owned_by_me(path: &Path) -> bool {
    std::fs::symlink_metadata(path).is_ok_and(|m| m.uid() == my_uid())
}

/// Where iceoryx2 puts shared-memory segments: one namespace for the host.
pub const SHM_DIR: &str = "/dev/shm";

/// Takes group and other access away from this user's files named
/// `prefix…` in /dev/shm and under `root` (and from the folders that hold
/// them there): files become 0600 at most, folders 0700. Returns how many
/// were changed. Only files of this user are touched.
pub fn make_private(prefix: &str, root: &Path) -> std::io::Result<usize> {
    use std::os::unix::fs::PermissionsExt;
    fn visit(dir: &Path, prefix: &str, depth: usize, changed: &mut usize) -> std::io::Result<bool> {
        let Ok(entries) = std::fs::read_dir(dir) else { return Ok(false) };
        let mut found = false;
        for e in entries.flatten() {
            let path = e.path();
            let Ok(meta) = std::fs::symlink_metadata(&path) else { continue };
            if meta.uid() != my_uid() || meta.file_type().is_symlink() {
                continue;
            }
            let mine = e.file_name().to_string_lossy().starts_with(prefix);
            let holds = meta.is_dir() && depth > 0 && visit(&path, prefix, depth - 1, changed)?;
            if (mine || holds) && meta.mode() & 0o077 != 0 {
                let mode = meta.mode() & if meta.is_dir() { 0o700 } else { 0o600 };
                std::fs::set_permissions(&path, std::fs::Permissions::from_mode(mode))?;
                *changed += 1;
            }
            found |= mine || holds;
        }
        Ok(found)
    }
    let mut changed = 0;
    visit(Path::new(SHM_DIR), prefix, 0, &mut changed)?;
    visit(root, prefix, 3, &mut changed)?;
    Ok(changed)
}

/// A fresh prefix `hapf_<pid>_<8 hex>_`: unique per sweep and process, so
/// two sweeps on one host (of one user or of several) never share a service.
pub fn new_prefix() -> String {
    let nanos = std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH).map_or(0, |d| d.as_nanos());
    let salt = hapf_proto::job::fnv1a64(format!("{nanos}:{}", std::process::id()).as_bytes());
    format!("{PREFIX_HEAD}{}_{:08x}_", std::process::id(), salt as u32)
}

/// The pid in a hapf prefix `hapf_<pid>_<salt>_`.
pub fn prefix_pid(prefix: &str) -> Option<u32> {
    prefix.strip_prefix(PREFIX_HEAD)?.split('_').next()?.parse().ok()
}

/// The iceoryx2 configuration of one sweep's domain: the built-in defaults
/// (no config file is looked up), this user's root folder ([`ipc_root`]),
/// and the sweep's prefix.
pub fn domain_config(prefix: &str) -> Result<Config, String> {
    let root = ipc_root()?;
    domain_config_at(&root, prefix)
}

/// [`domain_config`] with a given root folder (which must exist).
pub fn domain_config_at(root: &Path, prefix: &str) -> Result<Config, String> {
    let mut cfg = Config::default();
    cfg.global.prefix = FileName::new(prefix.as_bytes()).map_err(|e| format!("bad iceoryx2 prefix `{prefix}`: {e:?}"))?;
    // iceoryx2 appends entries to the root, which must end in a separator.
    let text = format!("{}/", root.display().to_string().trim_end_matches('/'));
    let path = IoxPath::new(text.as_bytes()).map_err(|e| format!("bad iceoryx2 root folder `{text}`: {e:?}"))?;
    cfg.global.set_root_path(&path);
    Ok(cfg)
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::os::unix::fs::PermissionsExt;

    fn scratch(name: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("hapf-transport-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        let _ = std::fs::remove_file(&d);
        d
    }

    #[test]
    fn prefixes_are_unique_and_carry_the_pid() {
        let a = new_prefix();
        std::thread::sleep(std::time::Duration::from_millis(2));
        let b = new_prefix();
        assert_ne!(a, b);
        assert_eq!(prefix_pid(&a), Some(std::process::id()));
    }

    #[test]
    fn the_default_root_is_per_user() {
        assert_ne!(default_ipc_dir(0), default_ipc_dir(1000));
        assert_eq!(default_ipc_dir(1000), PathBuf::from("/tmp/hapf-1000"));
    }

    #[test]
    fn the_config_carries_root_and_prefix() {
        let cfg = domain_config_at(Path::new("/tmp/hapf-42"), "hapf_1_0badcafe_").unwrap();
        assert_eq!(cfg.global.root_path().to_string(), "/tmp/hapf-42/");
        assert_eq!(cfg.global.prefix.to_string(), "hapf_1_0badcafe_");
        assert!(domain_config_at(Path::new("/tmp/x"), "bad/prefix").is_err());
    }

    #[test]
    fn a_folder_of_ones_own_is_accepted_unless_others_can_write_to_it() {
        let d = scratch("private");
        std::fs::DirBuilder::new().mode(0o755).create(&d).unwrap();
        check_private_dir(&d, my_uid()).unwrap();
        assert_eq!(std::fs::metadata(&d).unwrap().mode() & 0o777, 0o755, "left as it was");
        std::fs::set_permissions(&d, std::fs::Permissions::from_mode(0o777)).unwrap();
        assert!(check_private_dir(&d, my_uid()).unwrap_err().contains("written by other users"));
        let _ = std::fs::remove_dir_all(&d);
    }

    #[test]
    fn another_users_folder_a_symlink_or_a_file_is_refused() {
        let d = scratch("owner");
        std::fs::create_dir(&d).unwrap();
        let e = check_private_dir(&d, my_uid().wrapping_add(1)).unwrap_err();
        assert!(e.contains("belongs to uid") && e.contains(IPC_DIR_ENV), "{e}");
        let link = scratch("link");
        std::os::unix::fs::symlink(&d, &link).unwrap();
        assert!(check_private_dir(&link, my_uid()).unwrap_err().contains("not a folder"));
        let file = scratch("file");
        std::fs::write(&file, b"").unwrap();
        assert!(check_private_dir(&file, my_uid()).unwrap_err().contains("not a folder"));
        for p in [&link, &file] {
            let _ = std::fs::remove_file(p);
        }
        let _ = std::fs::remove_dir_all(&d);
    }
}
