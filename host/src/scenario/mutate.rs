//! Random mutations of scenario text, for the fuzz tests of the parser and
//! the planner (here so the unit and the workspace-level tests share them).
//! Seeded: a failing case is reproduced from its seed alone.

use physrc_prng::Xoshiro256StarStar;

/// Fragments that tend to reach interesting corners: TOML structure,
/// extreme and non-finite numbers, wrong types, keys of the scenario format.
const SNIPPETS: &[&str] = &[
    "=",
    "[",
    "]",
    "{",
    "}",
    "\"",
    ",",
    ".",
    "\n",
    "#",
    "'",
    "[[task]]\n",
    "[sweep]\n",
    "[timing]\n",
    "[phases]\n",
    "[dump]\ncsv = true\n",
    "[run]\nisolate = true\n",
    "0",
    "-1",
    "1e308",
    "-1e308",
    "1e-320",
    "nan",
    "inf",
    "-inf",
    "-0.0",
    "9223372036854775807",
    "-9223372036854775808",
    "18446744073709551616",
    "4294967295",
    "\"x\"",
    "\"auto\"",
    "true",
    "[]",
    "{}",
    "[1, \"a\"]",
    "τ",
    "\u{0}",
    "\u{feff}",
    "tau = 0\n",
    "trials = 100001\n",
    "samples_per_step = 0\n",
    "washout = 9223372036854775807\n",
    "lambda = -1\n",
    "grid = { \"timing.tau\" = [1, -1] }\n",
    "grid = { \"drive.amplitude\" = [] }\n",
    "grid = { \"model.parameters.n\" = [1, 2] }\n",
    "grid = { \"task.0.plugin\" = [\"esn\"] }\n",
    "grid = { \"seed\" = [1] }\n",
    "grid = { \"task.9.names\" = [[]] }\n",
    "capacity = { degrees = 0, delays = 51 }\n",
    "capacity = { degrees = 4294967296, delays = 4294967296 }\n",
    "weights = [1e308]\n",
    "folds = 1\n",
    "nodes = []\n",
    "inputs = [\"u[99]\"]\n",
    "nodes = [\"x[5..2]\"]\n",
    "nodes = [\"x[0..18446744073709551615]\"]\n",
    "inputs = [\"[\"]\n",
    "plugin = \"./missing.so\"\n",
    "parameters = { seed = 1 }\n",
    "which = \"some\"\n",
    "1979-05-27T07:32:00Z",
];

/// A mutator over one base text.
pub struct Mutator {
    rng: Xoshiro256StarStar,
}

impl Mutator {
    pub fn new(seed: u64) -> Mutator {
        Mutator {
            rng: Xoshiro256StarStar::seed_from_u64(seed),
        }
    }

    fn below(&mut self, n: usize) -> usize {
        if n == 0 {
            0
        } else {
            (self.rng.next_u64() % n as u64) as usize
        }
    }

    /// 1 to 4 random edits of `base`.
    pub fn mutate(&mut self, base: &str) -> String {
        let mut text: Vec<char> = base.chars().collect();
        let edits = 1 + self.below(4);
        for _ in 0..edits {
            self.edit(&mut text);
        }
        text.into_iter().collect()
    }

    fn edit(&mut self, text: &mut Vec<char>) {
        let at = self.below(text.len() + 1);
        match self.below(9) {
            // Delete a short run of characters.
            0 => {
                let end = (at + 1 + self.below(12)).min(text.len());
                text.drain(at.min(end)..end);
            }
            // Insert a snippet.
            1 | 2 => {
                let snippet = SNIPPETS[self.below(SNIPPETS.len())];
                text.splice(at..at, snippet.chars());
            }
            // Replace a number with another snippet (often an extreme value).
            3 | 4 => {
                let digits: Vec<usize> = (0..text.len())
                    .filter(|&i| text[i].is_ascii_digit())
                    .collect();
                if let Some(&start) = digits.get(self.below(digits.len())) {
                    let mut end = start;
                    while end < text.len()
                        && (text[end].is_ascii_alphanumeric() || text[end] == '.')
                    {
                        end += 1;
                    }
                    let snippet = SNIPPETS[self.below(SNIPPETS.len())];
                    text.splice(start..end, snippet.chars());
                }
            }
            // Line edits: delete, duplicate or swap lines.
            5 | 6 => {
                let s: String = text.iter().collect();
                let mut lines: Vec<&str> = s.lines().collect();
                if lines.is_empty() {
                    return;
                }
                let i = self.below(lines.len());
                let j = self.below(lines.len());
                match self.below(3) {
                    0 => {
                        lines.remove(i);
                    }
                    1 => lines.insert(j, lines[i]),
                    _ => lines.swap(i, j),
                }
                *text = lines.join("\n").chars().collect();
                text.push('\n');
            }
            // Replace one character with a random printable one.
            7 => {
                if at < text.len() {
                    text[at] = char::from(b' ' + self.below(95) as u8);
                }
            }
            // Truncate.
            _ => text.truncate(at),
        }
    }
}

/// Cases per fuzz test: `PHYSRC_FUZZ_CASES`, else `default`.
pub fn cases(default: usize) -> usize {
    std::env::var("PHYSRC_FUZZ_CASES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(default)
}

/// The first seed: `PHYSRC_FUZZ_SEED` (to reproduce a case), else fixed.
pub fn first_seed() -> u64 {
    std::env::var("PHYSRC_FUZZ_SEED")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(0x5eed)
}
