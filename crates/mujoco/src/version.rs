//! The decoding of MuJoCo's version numbers (`mjVERSION_HEADER`,
//! `mj_version()`), shared by the build script (`#[path]`) and the crate, so
//! the message of the build and the engine's version never disagree.

/// `(major, minor, patch)` of a version number as MuJoCo encodes it: one
/// digit per part up to 3.x (`222` is 2.2.2, `330` is 3.3.0); three digits
/// per part from 4.0 on (`4002000` is 4.2.0). The encodings are told apart
/// by magnitude: the first is below 1000, the second at least 10⁶.
#[must_use]
pub(crate) fn decode(v: u32) -> (u32, u32, u32) {
    if v < 1000 {
        (v / 100, (v / 10) % 10, v % 10)
    } else {
        (v / 1_000_000, (v / 1000) % 1000, v % 1000)
    }
}

/// `major.minor.patch` of a version number ([`decode`]).
#[must_use]
pub(crate) fn display(v: u32) -> String {
    let (major, minor, patch) = decode(v);
    format!("{major}.{minor}.{patch}")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn both_encodings_decode_to_the_release_numbers() {
        for (raw, text) in [
            (222, "2.2.2"),
            (330, "3.3.0"),
            (4_002_000, "4.2.0"),
            (4_000_001, "4.0.1"),
            (4_010_012, "4.10.12"),
            (12_003_004, "12.3.4"),
        ] {
            assert_eq!(display(raw), text, "{raw}");
        }
    }

    /// The header of the engine this crate was built against decodes to
    /// the version the library reports (the build script's message shows
    /// the same text: it calls this module).
    #[test]
    fn the_header_decodes_to_the_library_version() {
        assert_eq!(
            display(crate::sys::mjVERSION_HEADER),
            crate::version_string()
        );
    }
}
