//! Fetch commands in free text, English or Chinese: which object, in which room, and what to do
//! with it ("find a coke in the conference room", "去厨房拿苹果").
//!
//! The text is split into units: a run of non-CJK letters and digits is one unit (an English word),
//! each CJK character is a unit of its own, so Chinese (written without spaces) is matched as a
//! substring and English on word boundaries. Object and room phrases (names and synonyms, case
//! insensitive; an English phrase's last word may carry a plural `s`, `es` or `y`→`ies`) are
//! matched everywhere; the longest phrase wins ("coffee cup" over "cup", "office 2" over "office"),
//! and the units it covers are not used again. The verb is looked for in what is left.

use crate::mack::{edit_distance, Knowledge};

/// What the command asks the robot to do.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Verb {
    /// "find", 找 (also the verb when none is given).
    Find,
    /// "fetch", 拿.
    Fetch,
    /// "bring", 带.
    Bring,
    /// "go to", 去.
    GoTo,
    /// "where is", 在哪.
    WhereIs,
    /// "get".
    Get,
    /// "look for".
    LookFor,
}

/// A parsed command.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Command {
    /// The vocabulary name (not the synonym) of the object.
    pub object: String,
    /// The name (not the synonym) of the room, if one was named.
    pub room: Option<String>,
    /// What to do.
    pub verb: Verb,
}

/// Why a command was not understood.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum CommandError {
    /// Nothing but spaces and punctuation.
    #[error("the command is empty")]
    Empty,
    /// Words that may name an object, but no vocabulary name or synonym matched.
    #[error("unknown object '{text}' (closest: {})", closest.join(", "))]
    UnknownObject {
        /// The words taken for the object (verbs, rooms and filler words removed).
        text: String,
        /// Up to 5 names or synonyms closest in edit distance, closest first.
        closest: Vec<String>,
    },
    /// A room was named with "in the X" but X is no known room.
    #[error("unknown room '{text}' (closest: {})", closest.join(", "))]
    UnknownRoom {
        /// X.
        text: String,
        /// Up to 5 room names or synonyms closest in edit distance, closest first.
        closest: Vec<String>,
    },
    /// The command names no object at all ("go to the kitchen").
    #[error("the command names no object{}", room.as_ref().map(|r| format!(" (room '{r}')")).unwrap_or_default())]
    NoObject {
        /// The room it named, if any.
        room: Option<String>,
    },
}

/// The `(name, synonyms)` pairs of a knowledge base's vocabulary, for [`parse_command`].
pub fn vocabulary_of(knowledge: &Knowledge) -> Vec<(String, Vec<String>)> {
    knowledge.entries.iter().map(|e| (e.name.clone(), e.synonyms.clone())).collect()
}

const VERBS: &[(&str, Verb)] = &[
    ("find", Verb::Find),
    ("fetch", Verb::Fetch),
    ("bring", Verb::Bring),
    ("go to", Verb::GoTo),
    ("where is", Verb::WhereIs),
    ("where are", Verb::WhereIs),
    ("wheres", Verb::WhereIs),
    ("get", Verb::Get),
    ("look for", Verb::LookFor),
    ("找", Verb::Find),
    ("拿", Verb::Fetch),
    ("带", Verb::Bring),
    ("去", Verb::GoTo),
    ("在哪", Verb::WhereIs),
];

/// Words that are neither object nor room (left out of the text reported for an unknown object).
const FILLER: &[&str] = &[
    "a", "an", "the", "me", "my", "our", "your", "please", "to", "in", "from", "for", "of", "some", "any", "and",
    "then", "is", "are", "at", "on", "can", "could", "would", "you", "i", "it", "up", "one", "two", "this", "that",
    "帮", "我", "一", "下", "里", "的", "把", "给", "个", "那", "这", "请", "在", "哪", "儿", "面", "来", "吧", "呢",
    "你", "能", "可", "以", "些",
];
const ARTICLES: &[&str] = &["the", "a", "an", "my", "our", "your"];
const ROOM_STOP: &[&str] = &["and", "then", "please", "to", "for", "from", "with", "now"];

fn is_cjk(c: char) -> bool {
    matches!(c as u32, 0x3400..=0x4DBF | 0x4E00..=0x9FFF | 0xF900..=0xFAFF | 0x20000..=0x2FFFF)
}

/// Splits lower-cased text into units: English words and single CJK characters. Apostrophes join.
fn units(s: &str) -> Vec<String> {
    let mut out = Vec::new();
    let mut cur = String::new();
    for c in s.chars().flat_map(char::to_lowercase) {
        if is_cjk(c) {
            if !cur.is_empty() {
                out.push(std::mem::take(&mut cur));
            }
            out.push(c.to_string());
        } else if c.is_alphanumeric() {
            cur.push(c);
        } else if c != '\'' && c != '’' && !cur.is_empty() {
            out.push(std::mem::take(&mut cur));
        }
    }
    if !cur.is_empty() {
        out.push(cur);
    }
    out
}

/// Joins units: a space between two English words, none next to a CJK character.
fn join(us: &[&str]) -> String {
    let mut s = String::new();
    for (i, u) in us.iter().enumerate() {
        let cjk = |w: &str| w.chars().any(is_cjk);
        if i > 0 && !cjk(u) && !cjk(us[i - 1]) {
            s.push(' ');
        }
        s.push_str(u);
    }
    s
}

/// Whether text unit `t` is phrase unit `p`, or (for the phrase's last unit) its plural.
fn unit_matches(t: &str, p: &str, last: bool) -> bool {
    if t == p {
        return true;
    }
    if !last || !p.chars().all(|c| c.is_ascii_alphabetic()) {
        return false;
    }
    t.strip_prefix(p).is_some_and(|rest| rest == "s" || rest == "es")
        || p.strip_suffix('y').is_some_and(|stem| t.strip_prefix(stem) == Some("ies"))
}

/// Start positions where `phrase` occurs in `text`, skipping masked units.
fn occurrences(text: &[String], mask: &[bool], phrase: &[String], plurals: bool) -> Vec<usize> {
    let n = phrase.len();
    if n == 0 || n > text.len() {
        return Vec::new();
    }
    (0..=text.len() - n)
        .filter(|&s| (0..n).all(|k| !mask[s + k] && unit_matches(&text[s + k], &phrase[k], plurals && k + 1 == n)))
        .collect()
}

/// Up to 5 of the names and synonyms closest to `text` in edit distance (ties by name).
fn closest<N, V, S>(text: &str, list: &[(N, V)]) -> Vec<String>
where
    N: AsRef<str>,
    V: AsRef<[S]>,
    S: AsRef<str>,
{
    let text = text.to_lowercase();
    let mut all: Vec<(usize, String)> = list
        .iter()
        .flat_map(|(n, syn)| {
            std::iter::once(n.as_ref().to_string()).chain(syn.as_ref().iter().map(|s| s.as_ref().to_string()))
        })
        .map(|n| (edit_distance(&text, &n.to_lowercase()), n))
        .collect();
    all.sort();
    all.dedup_by(|a, b| a.1 == b.1);
    all.into_iter().take(5).map(|(_, n)| n).collect()
}

/// A phrase found in the text.
struct Found {
    room: bool,
    index: usize,
    start: usize,
    len: usize,
    chars: usize,
}

/// Parses a fetch command. `vocabulary` and `rooms` are `(name, synonyms)` pairs (see
/// [`vocabulary_of`]); the command returns the names. With no verb in the text the verb is
/// [`Verb::Find`]; with "go to"/去 and another verb ("去厨房拿苹果") the other verb wins; otherwise
/// the first verb does.
pub fn parse_command<N, V, S, RN, RV, RS>(
    text: &str,
    vocabulary: &[(N, V)],
    rooms: &[(RN, RV)],
) -> Result<Command, CommandError>
where
    N: AsRef<str>,
    V: AsRef<[S]>,
    S: AsRef<str>,
    RN: AsRef<str>,
    RV: AsRef<[RS]>,
    RS: AsRef<str>,
{
    let t = units(text);
    if t.is_empty() {
        return Err(CommandError::Empty);
    }
    let mut mask = vec![false; t.len()];

    // Every occurrence of every object and room phrase.
    let mut found = Vec::new();
    let mut collect = |room: bool, index: usize, phrase: &str| {
        let p = units(phrase);
        let chars = p.iter().map(|u| u.chars().count()).sum::<usize>() + p.len().saturating_sub(1);
        for start in occurrences(&t, &mask, &p, true) {
            found.push(Found { room, index, start, len: p.len(), chars });
        }
    };
    for (i, (n, syn)) in vocabulary.iter().enumerate() {
        collect(false, i, n.as_ref());
        syn.as_ref().iter().for_each(|s| collect(false, i, s.as_ref()));
    }
    for (i, (n, syn)) in rooms.iter().enumerate() {
        collect(true, i, n.as_ref());
        syn.as_ref().iter().for_each(|s| collect(true, i, s.as_ref()));
    }
    // Longest first, then earliest; one object and one room, never overlapping.
    found.sort_by(|a, b| b.chars.cmp(&a.chars).then(a.start.cmp(&b.start)));
    let (mut object, mut room) = (None, None);
    for f in &found {
        let slot = if f.room { &mut room } else { &mut object };
        if slot.is_some() || mask[f.start..f.start + f.len].iter().any(|&m| m) {
            continue;
        }
        *slot = Some(f.index);
        mask[f.start..f.start + f.len].iter_mut().for_each(|m| *m = true);
    }

    // The verb, in what is left.
    let mut verbs: Vec<(usize, usize, Verb)> = Vec::new();
    for &(phrase, verb) in VERBS {
        let p = units(phrase);
        for s in occurrences(&t, &mask, &p, false) {
            verbs.push((s, p.len(), verb));
        }
    }
    verbs.sort_by_key(|&(s, _, v)| (v == Verb::GoTo, s));
    let verb = verbs.first().map_or(Verb::Find, |v| v.2);
    for &(s, len, _) in &verbs {
        mask[s..s + len].iter_mut().for_each(|m| *m = true);
    }

    // "in the X" naming no known room.
    let mut unknown_room = None;
    if room.is_none() {
        if let Some(i) = (0..t.len()).find(|&i| !mask[i] && t[i] == "in") {
            let mut j = i + 1;
            if j < t.len() && !mask[j] && ARTICLES.contains(&t[j].as_str()) {
                j += 1;
            }
            let k = (j..t.len()).find(|&k| mask[k] || ROOM_STOP.contains(&t[k].as_str())).unwrap_or(t.len());
            if k > j {
                let words: Vec<&str> = t[j..k].iter().map(String::as_str).collect();
                unknown_room = Some(join(&words));
                mask[i..k].iter_mut().for_each(|m| *m = true);
            }
        }
    }

    let room_name = room.map(|i| rooms[i].0.as_ref().to_string());
    let Some(object) = object else {
        let rest: Vec<&str> =
            (0..t.len()).filter(|&i| !mask[i] && !FILLER.contains(&t[i].as_str())).map(|i| t[i].as_str()).collect();
        if rest.is_empty() {
            return Err(CommandError::NoObject { room: room_name });
        }
        let text = join(&rest);
        let closest = closest(&text, vocabulary);
        return Err(CommandError::UnknownObject { text, closest });
    };
    if let Some(text) = unknown_room {
        let closest = closest(&text, rooms);
        return Err(CommandError::UnknownRoom { text, closest });
    }
    Ok(Command { object: vocabulary[object].0.as_ref().to_string(), room: room_name, verb })
}

#[cfg(test)]
mod tests {
    use super::*;

    type Lex = Vec<(&'static str, Vec<&'static str>)>;

    fn vocab() -> Lex {
        vec![
            ("cup", vec!["mug", "杯子", "杯"]),
            ("coffee cup", vec!["咖啡杯"]),
            ("coke", vec!["cola", "可乐"]),
            ("apple", vec!["苹果"]),
            ("glass", vec!["玻璃杯"]),
            ("bottle", vec!["瓶子"]),
            ("phone", vec!["cell phone", "mobile phone", "手机"]),
            ("battery", vec!["电池"]),
            ("latte", vec!["拿铁"]),
        ]
    }

    fn rooms() -> Lex {
        vec![
            ("conference room", vec!["meeting room", "会议室"]),
            ("kitchen", vec!["厨房"]),
            ("office", vec!["办公室"]),
            ("office 2", vec!["二号办公室", "2号办公室"]),
        ]
    }

    fn parse(s: &str) -> Result<Command, CommandError> {
        parse_command(s, &vocab(), &rooms())
    }

    #[test]
    fn english_and_chinese_phrasings() {
        use Verb::*;
        let table: &[(&str, &str, Option<&str>, Verb)] = &[
            ("find a coke in the conference room", "coke", Some("conference room"), Find),
            ("bring me the coffee cup", "coffee cup", None, Bring),
            ("where is my mug?", "cup", None, WhereIs),
            ("go to the apple in the kitchen", "apple", Some("kitchen"), GoTo),
            ("Fetch the apples from the kitchen", "apple", Some("kitchen"), Fetch),
            ("get me two glasses", "glass", None, Get),
            ("look for the bottles in office 2", "bottle", Some("office 2"), LookFor),
            ("Where's the phone?", "phone", None, WhereIs),
            ("please find my cell phone in the office", "phone", Some("office"), Find),
            ("COFFEE CUPS in the Kitchen", "coffee cup", Some("kitchen"), Find),
            ("go to the kitchen and get the apple", "apple", Some("kitchen"), Get),
            ("look for a cup", "cup", None, LookFor),
            ("bring the cola to the meeting room", "coke", Some("conference room"), Bring),
            ("where are the batteries", "battery", None, WhereIs),
            ("帮我找一下会议室里的杯子", "cup", Some("conference room"), Find),
            ("去厨房拿苹果", "apple", Some("kitchen"), Fetch),
            ("可乐在哪里？", "coke", None, WhereIs),
            ("把咖啡杯带给我", "coffee cup", None, Bring),
            ("去二号办公室找我的手机", "phone", Some("office 2"), Find),
            ("去办公室找瓶子", "bottle", Some("office"), Find),
            ("拿一个苹果", "apple", None, Fetch),
            ("去厨房找拿铁", "latte", Some("kitchen"), Find),
        ];
        let mut n = 0;
        for &(text, object, room, verb) in table {
            let c = parse(text).unwrap_or_else(|e| panic!("{text}: {e}"));
            assert_eq!(c, Command { object: object.into(), room: room.map(String::from), verb }, "{text}");
            n += 1;
        }
        assert!(n >= 18);
    }

    #[test]
    fn longest_phrase_wins() {
        assert_eq!(parse("find the coffee cup").unwrap().object, "coffee cup");
        assert_eq!(parse("find the cup").unwrap().object, "cup");
        assert_eq!(parse("找咖啡杯").unwrap().object, "coffee cup");
        assert_eq!(parse("找杯子").unwrap().object, "cup");
        assert_eq!(parse("find a mug in office 2").unwrap().room.as_deref(), Some("office 2"));
        assert_eq!(parse("find a mug in the office").unwrap().room.as_deref(), Some("office"));
    }

    #[test]
    fn words_inside_other_words_do_not_match() {
        // "get" is not found inside "target", "cup" not inside "cupboard".
        assert_eq!(parse("target the cup").unwrap().verb, Verb::Find);
        assert!(matches!(parse("find the cupboard"), Err(CommandError::UnknownObject { .. })));
    }

    #[test]
    fn unknown_object_reports_the_closest_names() {
        match parse("find a cop in the kitchen") {
            Err(CommandError::UnknownObject { text, closest }) => {
                assert_eq!(text, "cop");
                assert_eq!(closest.len(), 5);
                assert_eq!(closest[0], "cup");
            }
            other => panic!("{other:?}"),
        }
        match parse("找勺子") {
            Err(CommandError::UnknownObject { text, closest }) => {
                assert_eq!(text, "勺子");
                assert_eq!(closest.len(), 5);
            }
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn unknown_room_reports_the_closest_rooms() {
        match parse("find a cup in the kitchens") {
            Ok(c) => assert_eq!(c.room.as_deref(), Some("kitchen")),
            other => panic!("{other:?}"),
        }
        match parse("find a cup in the kichen please") {
            Err(CommandError::UnknownRoom { text, closest }) => {
                assert_eq!(text, "kichen");
                assert_eq!(closest[0], "kitchen");
                assert!(closest.len() <= 5);
            }
            other => panic!("{other:?}"),
        }
        match parse("bring the mug in the living room") {
            Err(CommandError::UnknownRoom { text, .. }) => assert_eq!(text, "living room"),
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn empty_and_objectless_commands() {
        assert_eq!(parse(""), Err(CommandError::Empty));
        assert_eq!(parse("  ?! 。"), Err(CommandError::Empty));
        assert_eq!(parse("go to the kitchen"), Err(CommandError::NoObject { room: Some("kitchen".into()) }));
        assert_eq!(parse("去会议室"), Err(CommandError::NoObject { room: Some("conference room".into()) }));
        assert_eq!(parse("find"), Err(CommandError::NoObject { room: None }));
    }

    #[test]
    fn owned_vocabularies_work_too() {
        let v: Vec<(String, Vec<String>)> = vec![("cup".into(), vec!["mug".into()])];
        let r: Vec<(String, Vec<String>)> = vec![];
        assert_eq!(parse_command("get the MUGS", &v, &r).unwrap().object, "cup");
    }
}
