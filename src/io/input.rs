//! Reading an input file a user names (scenario, parameter and criteria JSON): only a regular
//! file is opened, so a FIFO or a device given by mistake is refused instead of blocking the
//! run forever (or reading `/dev/zero` without end), and a UTF-8 byte-order mark gets a message
//! that says so instead of a JSON syntax error at line 1 column 1.

use std::io::{Error, ErrorKind};
use std::path::Path;

/// The UTF-8 byte-order mark some editors put at the start of a file.
const BOM: &str = "\u{feff}";

/// Reads `path` as UTF-8 text after checking that it is a regular file.
///
/// # Errors
/// The OS error (not found, permission denied), or [`ErrorKind::InvalidInput`] for a directory,
/// FIFO, socket or device, or [`ErrorKind::InvalidData`] for text that starts with a
/// byte-order mark; each message says what was expected.
pub fn read_text(path: &Path) -> std::io::Result<String> {
    // `metadata` follows symlinks and never opens the file, so it cannot block on a FIFO.
    let kind = std::fs::metadata(path)?.file_type();
    if !kind.is_file() {
        return Err(Error::new(
            ErrorKind::InvalidInput,
            format!(
                "not a regular file (it is a {}); expected a JSON file",
                describe(&kind)
            ),
        ));
    }
    let text = std::fs::read_to_string(path)?;
    if text.starts_with(BOM) {
        return Err(Error::new(
            ErrorKind::InvalidData,
            "the file starts with a UTF-8 byte-order mark (EF BB BF); save it as UTF-8 without one",
        ));
    }
    Ok(text)
}

/// What a non-regular file is, for messages.
pub fn describe(kind: &std::fs::FileType) -> &'static str {
    use std::os::unix::fs::FileTypeExt;
    if kind.is_dir() {
        "directory"
    } else if kind.is_fifo() {
        "FIFO"
    } else if kind.is_socket() {
        "socket"
    } else if kind.is_char_device() || kind.is_block_device() {
        "device"
    } else {
        "special file"
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_device_a_directory_and_a_bom_are_refused_with_what_they_are() {
        let e = read_text(Path::new("/dev/null")).unwrap_err();
        assert!(e.to_string().contains("it is a device"), "{e}");
        let e = read_text(Path::new("/tmp")).unwrap_err();
        assert!(e.to_string().contains("it is a directory"), "{e}");
        let p = std::env::temp_dir().join(format!("cosim-bom-{}.json", std::process::id()));
        std::fs::write(&p, "\u{feff}{}").unwrap();
        let e = read_text(&p).unwrap_err();
        let _ = std::fs::remove_file(&p);
        assert!(e.to_string().contains("byte-order mark"), "{e}");
    }
}
