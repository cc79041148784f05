//! report.md.

/// TEMPORARY (lead): helper E replaces this with the real report writer.
pub fn write_reports(_dir: &std::path::Path) -> Result<(), hapf_proto::InputError> {
    Ok(())
}
