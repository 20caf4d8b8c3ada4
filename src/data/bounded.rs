//! Reading a whole text file that outside hands supply (outputs files,
//! prompt files) with a size bound: never more than the bound plus one byte
//! is read, so `/dev/zero` or a huge file is refused at once.

use std::io::Read;
use std::path::Path;

/// Why a bounded read gave no text.
#[derive(Debug)]
pub enum BoundedReadError {
    /// Opening or reading failed, or the bytes are not UTF-8 (`InvalidData`).
    Io(std::io::Error),
    /// The file holds more than the bound.
    TooLarge,
}

/// The text of `path`, refused when it holds more than `limit` bytes.
pub fn read_text(path: &Path, limit: u64) -> Result<String, BoundedReadError> {
    let mut bytes = Vec::new();
    std::fs::File::open(path)
        .and_then(|f| f.take(limit + 1).read_to_end(&mut bytes))
        .map_err(BoundedReadError::Io)?;
    if bytes.len() as u64 > limit {
        return Err(BoundedReadError::TooLarge);
    }
    String::from_utf8(bytes)
        .map_err(|e| BoundedReadError::Io(std::io::Error::new(std::io::ErrorKind::InvalidData, e)))
}
