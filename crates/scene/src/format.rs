//! Our race file format (RON or JSON) and loading of any supported race file.
//!
//! Our format is `Race` as serde sees it (crates/scene/src/race.rs), with unknown keys rejected.
//! Every loader ends the same way: normalise, then validate, so a `Race` handed out is always
//! one that passed `validate::validate`.

use crate::book::parse_book_race;
use crate::geom::signed_area_xz;
use crate::race::Race;
use crate::validate::{RaceError, validate};
use std::io::Read;
use std::path::Path;

/// Larger race files are refused before they are read: the book's are 13–21 KB.
pub const MAX_RACE_FILE_BYTES: usize = 16 * 1024 * 1024;

/// The syntax of a race file.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum RaceFormat {
    /// Ours, `.ron`.
    Ron,
    /// Ours, `.json`.
    Json,
    /// The book's `NVMC.DefaultRace = {…}` JavaScript, `.js`.
    Book,
}

impl RaceFormat {
    /// Picks the format from the file's extension, ignoring case.
    pub fn from_path(path: &Path) -> Option<RaceFormat> {
        let extension = path.extension()?.to_str()?.to_ascii_lowercase();
        match extension.as_str() {
            "ron" => Some(RaceFormat::Ron),
            "json" => Some(RaceFormat::Json),
            "js" => Some(RaceFormat::Book),
            _ => None,
        }
    }
}

/// Reads, parses, normalises and validates a race file of any supported format.
pub fn load_race(path: &Path) -> Result<Race, RaceError> {
    let file = path.display().to_string();
    let Some(kind) = RaceFormat::from_path(path) else {
        return Err(RaceError::new(&file, "file", "unknown extension; expected .ron, .json or .js"));
    };
    let text = read_bounded(path, &file)?;
    parse_race(&text, &file, kind)
}

fn read_bounded(path: &Path, file: &str) -> Result<String, RaceError> {
    let unreadable = |e: std::io::Error| RaceError::new(file, "file", format!("cannot read: {e}"));
    let handle = std::fs::File::open(path).map_err(unreadable)?;
    // Read one byte past the limit rather than trusting the size metadata, which a pipe or a
    // growing file would not give.
    let mut bytes = Vec::new();
    handle.take(MAX_RACE_FILE_BYTES as u64 + 1).read_to_end(&mut bytes).map_err(unreadable)?;
    if bytes.len() > MAX_RACE_FILE_BYTES {
        return Err(too_large(file));
    }
    String::from_utf8(bytes).map_err(|e| {
        RaceError::new(file, "file", format!("is not UTF-8 text (bad byte at offset {})", e.utf8_error().valid_up_to()))
    })
}

fn too_large(file: &str) -> RaceError {
    RaceError::new(
        file,
        "file",
        format!("is larger than {} MiB; race files are far smaller", MAX_RACE_FILE_BYTES >> 20),
    )
}

/// Parses race text of the given format; `file` names it in errors (and, for the book's
/// format, gives the race its name). Normalises and validates like `load_race`.
pub fn parse_race(text: &str, file: &str, kind: RaceFormat) -> Result<Race, RaceError> {
    if text.len() > MAX_RACE_FILE_BYTES {
        return Err(too_large(file));
    }
    let mut race = match kind {
        RaceFormat::Ron => ron::from_str::<Race>(text).map_err(|e| {
            let at = e.position;
            RaceError::new(file, format!("{}:{}", at.line, at.col), one_line(&e.code.to_string()))
        })?,
        RaceFormat::Json => serde_json::from_str::<Race>(text).map_err(|e| {
            let message = e.to_string();
            // serde_json appends " at line L column C"; the position goes in `field` instead.
            let what = message.rsplit_once(" at line ").map_or(message.as_str(), |(what, _)| what);
            RaceError::new(file, format!("{}:{}", e.line(), e.column()), one_line(what))
        })?,
        RaceFormat::Book => parse_book_race(text, file)?,
    };
    normalise(&mut race);
    validate(&race, file)?;
    Ok(race)
}

fn one_line(message: &str) -> String {
    message.split_whitespace().collect::<Vec<_>>().join(" ")
}

/// Puts a parsed race in the form the rest of the crate assumes: footprints counter-clockwise
/// seen from above (the book promises this, Appendix A.1, but its own files are the other way
/// round in our y-up view) with their heights kept on the same corners, and a unit sun direction.
fn normalise(race: &mut Race) {
    for building in &mut race.buildings {
        let paired = building.footprint.len() == building.heights.len();
        if paired && signed_area_xz(&building.footprint) < 0.0 {
            building.footprint.reverse();
            building.heights.reverse();
        }
    }
    // Only off-unit vectors are rescaled: normalising a unit vector again may move its last bit,
    // and a saved race must load back equal. Dividing by the largest component first keeps the
    // squares in range: [1e30, 1e30, 0] has an infinite f32 length and [1e-30, 0, 0] a zero one.
    let sun = &mut race.weather.sun_direction;
    let largest = sun.abs().max_element();
    if largest.is_finite() && largest > 0.0 && (sun.length() - 1.0).abs() > 1e-6 {
        let scaled = *sun / largest;
        *sun = scaled / scaled.length();
    }
}

/// Our default race, designed for this project (assets/default-race.ron).
pub fn default_race() -> Race {
    let text = include_str!("../../../assets/default-race.ron");
    parse_race(text, "assets/default-race.ron", RaceFormat::Ron)
        .unwrap_or_else(|e| panic!("the embedded default race must load (a test checks it): {e}"))
}

/// Writes a race in our RON format, one point per line.
pub fn to_ron(race: &Race) -> String {
    ron::ser::to_string_pretty(race, ron::ser::PrettyConfig::default())
        .unwrap_or_else(|e| panic!("a Race has only plain data, so it always serialises: {e}"))
}
