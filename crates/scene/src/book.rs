//! Importer for the book's race files (`NVMC.DefaultRace = {…}` JS object literals).
//!
//! The book's clients load a race as a JavaScript file that assigns one object literal
//! (Appendix A.1 describes the fields). We read that literal with a small tokenizer and parser of
//! our own (numbers, unquoted keys, nested objects and arrays, trailing commas, comments), then
//! map the book's keys onto our `Race`. Errors name the book's key path (`track.leftCurb[7]`) or
//! the `line:col` of a syntax error; the importer never panics, whatever the text.

use crate::format::MAX_RACE_FILE_BYTES;
use crate::race::{Aabb, AreaLight, Building, Lamp, Race, StartPose, Track, Tree, Tunnel, Weather};
use crate::sim::{PhysicsStatic, forward_from_heading};
use crate::validate::{RaceError, area_light_corners};
use glam::{Mat4, Vec3};

/// Deeper nesting is refused: the book's files nest 4 levels, and the parser recurses.
const MAX_NESTING: usize = 32;
/// Longest number or identifier accepted, characters.
const MAX_WORD: usize = 64;
/// Margin around the contents of a file that gives no bbox, metres (see `content_bbox`).
const COMPUTED_BBOX_MARGIN: f32 = 5.0;
/// How far a derived photographer stands beside the right curb, and at what height, metres.
const PHOTOGRAPHER_BESIDE_ROAD: f32 = 2.0;
const PHOTOGRAPHER_HEIGHT: f32 = 1.5;
/// How far above the bbox a derived observer starts, metres.
const OBSERVER_ABOVE_BBOX: f32 = 10.0;

/// Parses a book race file. `file` names it in errors; its stem becomes the race's name.
/// The result is not yet normalised or validated: `format::parse_race` does both.
pub fn parse_book_race(text: &str, file: &str) -> Result<Race, RaceError> {
    if text.len() > MAX_RACE_FILE_BYTES {
        return Err(RaceError::new(file, "file", format!("is larger than {} MiB", MAX_RACE_FILE_BYTES >> 20)));
    }
    let root = Parser { text, at: 0, line: 1, col: 1, file }.parse_file()?;
    let name = std::path::Path::new(file).file_stem().map_or("book", |s| s.to_str().unwrap_or("book"));
    Mapper { file }.race(&root, name)
}

/// A position in the text, 1-based, for error messages.
#[derive(Clone, Copy, Debug)]
struct Pos {
    line: usize,
    col: usize,
}

impl std::fmt::Display for Pos {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}:{}", self.line, self.col)
    }
}

#[derive(Debug)]
enum Value {
    Number(f64),
    List(Vec<Node>),
    Object(Vec<Entry>),
}

#[derive(Debug)]
struct Node {
    value: Value,
    pos: Pos,
}

#[derive(Debug)]
struct Entry {
    key: String,
    key_pos: Pos,
    node: Node,
}

struct Parser<'a> {
    text: &'a str,
    at: usize,
    line: usize,
    col: usize,
    file: &'a str,
}

impl Parser<'_> {
    fn pos(&self) -> Pos {
        Pos { line: self.line, col: self.col }
    }

    fn error<T>(&self, message: impl Into<String>) -> Result<T, RaceError> {
        Err(RaceError::new(self.file, self.pos().to_string(), message))
    }

    fn peek(&self) -> Option<u8> {
        self.text.as_bytes().get(self.at).copied()
    }

    fn bump(&mut self) {
        if let Some(byte) = self.peek() {
            self.at += 1;
            if byte == b'\n' {
                self.line += 1;
                self.col = 1;
            } else if byte & 0xC0 != 0x80 {
                // Count characters, not the continuation bytes of UTF-8.
                self.col += 1;
            }
        }
    }

    fn starts_with(&self, prefix: &[u8]) -> bool {
        self.text.as_bytes().get(self.at..).is_some_and(|rest| rest.starts_with(prefix))
    }

    /// Skips white space and `//` and `/* */` comments.
    fn skip_trivia(&mut self) -> Result<(), RaceError> {
        loop {
            match self.peek() {
                Some(b) if b.is_ascii_whitespace() => self.bump(),
                Some(b'/') if self.starts_with(b"//") => {
                    while self.peek().is_some_and(|b| b != b'\n') {
                        self.bump();
                    }
                }
                Some(b'/') if self.starts_with(b"/*") => {
                    let start = self.pos();
                    self.bump();
                    self.bump();
                    while !self.starts_with(b"*/") {
                        if self.peek().is_none() {
                            return Err(RaceError::new(self.file, start.to_string(), "comment is never closed"));
                        }
                        self.bump();
                    }
                    self.bump();
                    self.bump();
                }
                _ => return Ok(()),
            }
        }
    }

    /// What stands at the current position, for error messages.
    fn found(&self) -> String {
        // `at` only ever stops after ASCII bytes, so it is a character boundary; `get` keeps
        // that an assumption rather than a panic.
        match self.text.get(self.at..).and_then(|rest| rest.chars().next()) {
            None => "the end of the file".into(),
            Some(c) => format!("{c:?}"),
        }
    }

    fn expect(&mut self, byte: u8) -> Result<(), RaceError> {
        self.skip_trivia()?;
        if self.peek() == Some(byte) {
            self.bump();
            Ok(())
        } else {
            self.error(format!("expected '{}', found {}", byte as char, self.found()))
        }
    }

    /// `NVMC.DefaultRace = {…};` (or a bare `{…}`), and nothing after it but trivia.
    fn parse_file(&mut self) -> Result<Node, RaceError> {
        self.skip_trivia()?;
        if self.peek().is_some_and(is_identifier_start) {
            self.identifier()?;
            self.skip_trivia()?;
            while self.peek() == Some(b'.') {
                self.bump();
                self.skip_trivia()?;
                self.identifier()?;
                self.skip_trivia()?;
            }
            self.expect(b'=')?;
        }
        self.skip_trivia()?;
        if self.peek() != Some(b'{') {
            return self.error(format!("expected the race object '{{', found {}", self.found()));
        }
        let root = self.value(0)?;
        self.skip_trivia()?;
        if self.peek() == Some(b';') {
            self.bump();
            self.skip_trivia()?;
        }
        if self.peek().is_some() {
            return self.error(format!("expected the end of the file after the race object, found {}", self.found()));
        }
        Ok(root)
    }

    fn identifier(&mut self) -> Result<String, RaceError> {
        let start = self.at;
        if !self.peek().is_some_and(is_identifier_start) {
            return self.error(format!("expected a name, found {}", self.found()));
        }
        while self.peek().is_some_and(|b| is_identifier_start(b) || b.is_ascii_digit()) {
            if self.at - start >= MAX_WORD {
                return self.error(format!("name longer than {MAX_WORD} characters"));
            }
            self.bump();
        }
        Ok(self.word(start))
    }

    /// The ASCII word from `start` to the current position.
    fn word(&self, start: usize) -> String {
        self.text.get(start..self.at).unwrap_or_default().to_owned()
    }

    fn value(&mut self, depth: usize) -> Result<Node, RaceError> {
        if depth >= MAX_NESTING {
            return self.error(format!("nested deeper than {MAX_NESTING} levels"));
        }
        self.skip_trivia()?;
        let pos = self.pos();
        let value = match self.peek() {
            Some(b'{') => Value::Object(self.object(depth)?),
            Some(b'[') => Value::List(self.list(depth)?),
            Some(b) if b == b'-' || b == b'.' || b.is_ascii_digit() => Value::Number(self.number()?),
            _ => {
                return self.error(format!("expected a number, '[' or '{{', found {}", self.found()));
            }
        };
        Ok(Node { value, pos })
    }

    fn list(&mut self, depth: usize) -> Result<Vec<Node>, RaceError> {
        self.bump();
        let mut items = Vec::new();
        loop {
            self.skip_trivia()?;
            if self.peek() == Some(b']') {
                self.bump();
                return Ok(items);
            }
            items.push(self.value(depth + 1)?);
            self.skip_trivia()?;
            match self.peek() {
                Some(b',') => self.bump(),
                Some(b']') => {}
                _ => return self.error(format!("expected ',' or ']', found {}", self.found())),
            }
        }
    }

    fn object(&mut self, depth: usize) -> Result<Vec<Entry>, RaceError> {
        self.bump();
        let mut entries = Vec::new();
        loop {
            self.skip_trivia()?;
            if self.peek() == Some(b'}') {
                self.bump();
                return Ok(entries);
            }
            let key_pos = self.pos();
            let key = self.identifier()?;
            self.expect(b':')?;
            let node = self.value(depth + 1)?;
            entries.push(Entry { key, key_pos, node });
            self.skip_trivia()?;
            match self.peek() {
                Some(b',') => self.bump(),
                Some(b'}') => {}
                _ => return self.error(format!("expected ',' or '}}', found {}", self.found())),
            }
        }
    }

    /// A JavaScript decimal literal with an optional minus: `-0.0`, `.5`, `1e-3`, `2E+4`.
    fn number(&mut self) -> Result<f64, RaceError> {
        let pos = self.pos();
        let start = self.at;
        if self.peek() == Some(b'-') {
            self.bump();
        }
        let mut previous = 0u8;
        while let Some(b) = self.peek() {
            let exponent_sign = (b == b'+' || b == b'-') && (previous == b'e' || previous == b'E');
            if !(b.is_ascii_digit() || b == b'.' || b == b'e' || b == b'E' || exponent_sign) {
                break;
            }
            if self.at - start >= MAX_WORD {
                return self.error(format!("number longer than {MAX_WORD} characters"));
            }
            previous = b;
            self.bump();
        }
        let word = self.word(start);
        // Rust's float syntax accepts the same decimal forms once words like "inf" are excluded,
        // which the loop above does.
        word.parse::<f64>().map_err(|_| RaceError::new(self.file, pos.to_string(), format!("'{word}' is not a number")))
    }
}

fn is_identifier_start(b: u8) -> bool {
    b.is_ascii_alphabetic() || b == b'_' || b == b'$'
}

fn child(path: &str, key: &str) -> String {
    if path.is_empty() { key.to_owned() } else { format!("{path}.{key}") }
}

/// The entries of one object after checking its keys: no unknown or repeated ones.
struct Fields<'a> {
    path: String,
    pos: Pos,
    entries: &'a [Entry],
}

impl<'a> Fields<'a> {
    fn get(&self, key: &str) -> Option<&'a Node> {
        self.entries.iter().find(|e| e.key == key).map(|e| &e.node)
    }
}

struct Mapper<'a> {
    file: &'a str,
}

impl Mapper<'_> {
    fn fail<T>(&self, field: impl Into<String>, message: impl Into<String>) -> Result<T, RaceError> {
        Err(RaceError::new(self.file, field, message))
    }

    fn fields<'n>(&self, node: &'n Node, path: &str, allowed: &[&str]) -> Result<Fields<'n>, RaceError> {
        let Value::Object(entries) = &node.value else {
            return self.fail(path, format!("expected an object {{…}} at {}", node.pos));
        };
        for (i, entry) in entries.iter().enumerate() {
            let field = child(path, &entry.key);
            if !allowed.contains(&entry.key.as_str()) {
                return self
                    .fail(field, format!("unknown key at {}; expected one of: {}", entry.key_pos, allowed.join(", ")));
            }
            if let Some(first) = entries[..i].iter().find(|e| e.key == entry.key) {
                return self.fail(field, format!("given twice, at {} and {}", first.key_pos, entry.key_pos));
            }
        }
        Ok(Fields { path: path.to_owned(), pos: node.pos, entries })
    }

    fn required<'n>(&self, fields: &Fields<'n>, key: &str) -> Result<&'n Node, RaceError> {
        match fields.get(key) {
            Some(node) => Ok(node),
            None => self.fail(child(&fields.path, key), format!("missing from the object at {}", fields.pos)),
        }
    }

    fn list<'n>(&self, node: &'n Node, path: &str) -> Result<&'n [Node], RaceError> {
        match &node.value {
            Value::List(items) => Ok(items),
            _ => self.fail(path, format!("expected a list […] at {}", node.pos)),
        }
    }

    fn number(&self, node: &Node, path: &str) -> Result<f32, RaceError> {
        match node.value {
            // Out-of-range values become infinite here and are reported by validation.
            Value::Number(n) => Ok(n as f32),
            _ => self.fail(path, format!("expected a number at {}", node.pos)),
        }
    }

    fn numbers(&self, node: &Node, path: &str) -> Result<Vec<f32>, RaceError> {
        let items = self.list(node, path)?;
        items.iter().enumerate().map(|(i, item)| self.number(item, &format!("{path}[{i}]"))).collect()
    }

    fn array<const N: usize>(&self, node: &Node, path: &str) -> Result<[f32; N], RaceError> {
        let numbers = self.numbers(node, path)?;
        numbers.try_into().map_err(|v: Vec<f32>| {
            RaceError::new(self.file, path, format!("expected {N} numbers, found {} at {}", v.len(), node.pos))
        })
    }

    fn point(&self, node: &Node, path: &str) -> Result<Vec3, RaceError> {
        self.array::<3>(node, path).map(Vec3::from_array)
    }

    /// A flat `x0, y0, z0, x1, …` list as points.
    fn points(&self, node: &Node, path: &str) -> Result<Vec<Vec3>, RaceError> {
        let numbers = self.numbers(node, path)?;
        if numbers.len() % 3 != 0 {
            return self.fail(path, format!("has {} numbers, not a multiple of 3 (x, y, z per point)", numbers.len()));
        }
        Ok(numbers.chunks_exact(3).map(|c| Vec3::new(c[0], c[1], c[2])).collect())
    }

    /// A closed curb: the book's files repeat the first point at the end; our loop closes itself.
    fn closed_curb(&self, node: &Node, path: &str) -> Result<Vec<Vec3>, RaceError> {
        let mut points = self.points(node, path)?;
        if points.len() > 1 && points.first() == points.last() {
            points.pop();
        }
        Ok(points)
    }

    fn objects<'n>(&self, node: Option<&'n Node>, path: &str, allowed: &[&str]) -> Result<Vec<Fields<'n>>, RaceError> {
        let Some(node) = node else {
            return Ok(Vec::new());
        };
        let items = self.list(node, path)?;
        items.iter().enumerate().map(|(i, item)| self.fields(item, &format!("{path}[{i}]"), allowed)).collect()
    }

    fn race(&self, root: &Node, name: &str) -> Result<Race, RaceError> {
        let top = self.fields(
            root,
            "",
            &[
                "startPosition",
                "photoPosition",
                "observerPosition",
                "bbox",
                "track",
                "tunnels",
                "buildings",
                "trees",
                "lamps",
                "arealigths",
                "arealights",
                "weather",
            ],
        )?;
        let track_fields =
            self.fields(self.required(&top, "track")?, "track", &["leftCurb", "rightCurb", "startPosition"])?;
        let track = Track {
            left: self.closed_curb(self.required(&track_fields, "leftCurb")?, "track.leftCurb")?,
            right: self.closed_curb(self.required(&track_fields, "rightCurb")?, "track.rightCurb")?,
        };
        // nvmc-config.js puts the start inside `track`, the race files at the top level.
        let start_position = match (top.get("startPosition"), track_fields.get("startPosition")) {
            (Some(node), None) => self.point(node, "startPosition")?,
            (None, Some(node)) => self.point(node, "track.startPosition")?,
            (Some(_), Some(_)) => {
                return self.fail("startPosition", "given both at the top level and in track");
            }
            (None, None) => {
                return self.fail("startPosition", "missing (at the top level or in track)");
            }
        };

        let tunnels = self
            .objects(top.get("tunnels"), "tunnels", &["height", "leftCurb", "rightCurb"])?
            .iter()
            .map(|t| {
                Ok(Tunnel {
                    left: self.points(self.required(t, "leftCurb")?, &child(&t.path, "leftCurb"))?,
                    right: self.points(self.required(t, "rightCurb")?, &child(&t.path, "rightCurb"))?,
                    height: self.number(self.required(t, "height")?, &child(&t.path, "height"))?,
                })
            })
            .collect::<Result<Vec<_>, RaceError>>()?;
        let buildings = self
            .objects(top.get("buildings"), "buildings", &["outline"])?
            .iter()
            .map(|b| self.building(b))
            .collect::<Result<Vec<_>, RaceError>>()?;
        let trees = self
            .objects(top.get("trees"), "trees", &["position", "height"])?
            .iter()
            .map(|t| Ok(Tree { position: self.position(t)?, height: self.height(t)? }))
            .collect::<Result<Vec<_>, RaceError>>()?;
        let lamps = self
            .objects(top.get("lamps"), "lamps", &["position", "height"])?
            .iter()
            .map(|l| Ok(Lamp { position: self.position(l)?, height: self.height(l)? }))
            .collect::<Result<Vec<_>, RaceError>>()?;
        // The book's files spell the key `arealigths`; the correct spelling is accepted too.
        let (light_key, light_node) = match (top.get("arealigths"), top.get("arealights")) {
            (Some(_), Some(_)) => {
                return self.fail("arealights", "given twice, as arealigths and arealights");
            }
            (Some(node), None) => ("arealigths", Some(node)),
            (None, node) => ("arealights", node),
        };
        let area_lights = self
            .objects(light_node, light_key, &["frame", "size", "color"])?
            .iter()
            .map(|l| {
                Ok(AreaLight {
                    // Column-major, like the book's SpiderGL matrices and glam's.
                    frame: Mat4::from_cols_array(
                        &self.array::<16>(self.required(l, "frame")?, &child(&l.path, "frame"))?,
                    ),
                    size: self.array::<2>(self.required(l, "size")?, &child(&l.path, "size"))?,
                    color: self.array::<3>(self.required(l, "color")?, &child(&l.path, "color"))?,
                })
            })
            .collect::<Result<Vec<_>, RaceError>>()?;
        let weather = self.weather(self.required(&top, "weather")?)?;

        let heading = heading_along_track(&track, start_position);
        let photographer_position = match top.get("photoPosition") {
            Some(node) => self.point(node, "photoPosition")?,
            None => photographer_beside(&track, start_position, heading),
        };
        let mut race = Race {
            name: name.to_owned(),
            bbox: Aabb { min: Vec3::ZERO, max: Vec3::ZERO },
            track,
            tunnels,
            buildings,
            trees,
            lamps,
            area_lights,
            weather,
            start: StartPose { position: start_position, heading },
            photographer_position,
            observer_position: Vec3::ZERO,
            car: PhysicsStatic::default(),
        };
        race.bbox = match top.get("bbox") {
            Some(node) => {
                let [x0, y0, z0, x1, y1, z1] = self.array::<6>(node, "bbox")?;
                Aabb { min: Vec3::new(x0, y0, z0), max: Vec3::new(x1, y1, z1) }
            }
            None => content_bbox(&race),
        };
        race.observer_position = match top.get("observerPosition") {
            Some(node) => self.point(node, "observerPosition")?,
            None => {
                let centre = race.bbox.center();
                Vec3::new(centre.x, race.bbox.max.y + OBSERVER_ABOVE_BBOX, centre.z)
            }
        };
        Ok(race)
    }

    fn position(&self, fields: &Fields) -> Result<Vec3, RaceError> {
        self.point(self.required(fields, "position")?, &child(&fields.path, "position"))
    }

    fn height(&self, fields: &Fields) -> Result<f32, RaceError> {
        self.number(self.required(fields, "height")?, &child(&fields.path, "height"))
    }

    /// `outline` lists x, y, z and the roof height for each corner in turn.
    fn building(&self, fields: &Fields) -> Result<Building, RaceError> {
        let path = child(&fields.path, "outline");
        let numbers = self.numbers(self.required(fields, "outline")?, &path)?;
        if numbers.len() % 4 != 0 {
            return self.fail(
                path,
                format!("has {} numbers, not a multiple of 4 (x, y, z, height per corner)", numbers.len()),
            );
        }
        let corners = numbers.chunks_exact(4);
        Ok(Building {
            footprint: corners.clone().map(|c| Vec3::new(c[0], c[1], c[2])).collect(),
            heights: corners.map(|c| c[3]).collect(),
        })
    }

    fn weather(&self, node: &Node) -> Result<Weather, RaceError> {
        let fields = self.fields(node, "weather", &["sunLightDirection", "cloudDensity", "rainStrength"])?;
        let sun = self.point(self.required(&fields, "sunLightDirection")?, "weather.sunLightDirection")?;
        // The book's files disagree on the sign: race-chapter4.js gives [0.4, 1, 0.6], pointing up
        // towards the sun, while nvmc-config.js gives [0, -1, 0], the direction the light travels.
        // A sun below the horizon lights nothing, so a downward vector can only mean the latter:
        // flip it to point towards the sun, as `Weather::sun_direction` is defined.
        let towards_sun = if sun.y < 0.0 { -sun } else { sun };
        Ok(Weather {
            sun_direction: towards_sun.normalize_or_zero(),
            cloud_density: self.number(self.required(&fields, "cloudDensity")?, "weather.cloudDensity")?,
            rain_strength: self.number(self.required(&fields, "rainStrength")?, "weather.rainStrength")?,
        })
    }
}

/// The segment of the closed centreline (midpoints of facing curb points) nearest to `position`
/// in the ground plane, as its index and its direction. `None` for a track with no usable segment.
fn nearest_centreline_segment(track: &Track, position: Vec3) -> Option<(usize, Vec3)> {
    let centre: Vec<Vec3> =
        track.left.iter().zip(&track.right).map(|(l, r)| 0.5 * (*l + *r) * Vec3::new(1.0, 0.0, 1.0)).collect();
    let target = position * Vec3::new(1.0, 0.0, 1.0);
    let mut best: Option<(f32, usize, Vec3)> = None;
    for (i, &a) in centre.iter().enumerate() {
        let b = centre[(i + 1) % centre.len()];
        let along = b - a;
        let length_squared = along.length_squared();
        if !(length_squared > 0.0 && length_squared.is_finite()) {
            continue;
        }
        let t = ((target - a).dot(along) / length_squared).clamp(0.0, 1.0);
        let distance = target.distance(a + t * along);
        if best.is_none_or(|(d, _, _)| distance < d) {
            best = Some((distance, i, along));
        }
    }
    best.map(|(_, i, along)| (i, along))
}

/// The book's files give no start heading (the book's client hard-codes 4.17 rad for its one
/// race). We point the car along the road where it stands: the direction of the centreline
/// segment nearest the start, as a heading with forward `(sin h, 0, cos h)`, in [0, 2π).
/// For race-chapter4.js that gives 4.34 rad, 0.17 rad from the client's value. A track whose
/// centre points all coincide has no direction and gives 0.
fn heading_along_track(track: &Track, start: Vec3) -> f32 {
    nearest_centreline_segment(track, start)
        .map_or(0.0, |(_, along)| along.x.atan2(along.z).rem_euclid(std::f32::consts::TAU))
}

/// Where a file gives no photographer: at eye height, a little beyond the right curb next to the
/// start, so that the first photograph shows the car on the road.
fn photographer_beside(track: &Track, start: Vec3, heading: f32) -> Vec3 {
    let half_width = nearest_centreline_segment(track, start)
        .and_then(|(i, _)| Some(0.5 * track.left.get(i)?.distance(*track.right.get(i)?)))
        .unwrap_or(0.0);
    let right = forward_from_heading(heading).cross(Vec3::Y);
    start + right * (half_width + PHOTOGRAPHER_BESIDE_ROAD) + Vec3::Y * PHOTOGRAPHER_HEIGHT
}

/// Where a file gives no bbox (nvmc-config.js), the box around everything in the race — curbs,
/// tunnel ceilings, building, tree and lamp tops, area lights, start and photographer — grown by
/// `COMPUTED_BBOX_MARGIN` on every side but the bottom, so that the ground starts at the lowest
/// element. The observer is left out: it is placed from this box.
fn content_bbox(race: &Race) -> Aabb {
    let up = |h: f32| Vec3::new(0.0, h, 0.0);
    let mut points: Vec<Vec3> = Vec::new();
    points.extend(race.track.left.iter().chain(&race.track.right));
    for tunnel in &race.tunnels {
        points.extend(tunnel.left.iter().chain(&tunnel.right).flat_map(|&p| [p, p + up(tunnel.height)]));
    }
    for building in &race.buildings {
        points.extend(building.footprint.iter().zip(&building.heights).flat_map(|(&p, &h)| [p, p + up(h)]));
    }
    points.extend(race.trees.iter().flat_map(|t| [t.position, t.position + up(t.height)]));
    points.extend(race.lamps.iter().flat_map(|l| [l.position, l.position + up(l.height)]));
    points.extend(race.area_lights.iter().flat_map(area_light_corners));
    points.push(race.start.position);
    points.push(race.photographer_position);
    let (min, max) =
        points.iter().fold((race.start.position, race.start.position), |(lo, hi), &p| (lo.min(p), hi.max(p)));
    let margin = Vec3::splat(COMPUTED_BBOX_MARGIN);
    Aabb { min: (min - margin).with_y(min.y), max: max + margin }
}
