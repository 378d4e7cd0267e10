//! A small argument parser: positionals, `--flag` and `--option VALUE`.

use std::collections::HashMap;

pub struct Args {
    pub positional: Vec<String>,
    pub flags: Vec<String>,
    pub options: HashMap<String, String>,
    /// Every value of each option, in order (options may repeat).
    pub all_options: HashMap<String, Vec<String>>,
}

impl Args {
    /// Parse `argv`; `with_value` lists the options that take a value,
    /// `flags` the boolean ones. Anything else starting with `--` is an error.
    pub fn parse(argv: &[String], with_value: &[&str], flags: &[&str]) -> Result<Args, String> {
        let mut a = Args { positional: Vec::new(), flags: Vec::new(), options: HashMap::new(), all_options: HashMap::new() };
        let mut i = 0;
        while i < argv.len() {
            let s = &argv[i];
            if let Some(name) = s.strip_prefix("--") {
                let (name, inline) = match name.split_once('=') {
                    Some((n, v)) => (n, Some(v.to_string())),
                    None => (name, None),
                };
                if with_value.contains(&name) {
                    let v = match inline {
                        Some(v) => v,
                        None => {
                            i += 1;
                            argv.get(i).cloned().ok_or_else(|| format!("option --{name} needs a value"))?
                        }
                    };
                    a.all_options.entry(name.to_string()).or_default().push(v.clone());
                    a.options.insert(name.to_string(), v);
                } else if flags.contains(&name) {
                    a.flags.push(name.to_string());
                } else {
                    return Err(format!("unknown option --{name}"));
                }
            } else {
                a.positional.push(s.clone());
            }
            i += 1;
        }
        Ok(a)
    }

    pub fn flag(&self, name: &str) -> bool {
        self.flags.iter().any(|f| f == name)
    }

    pub fn option(&self, name: &str) -> Option<&str> {
        self.options.get(name).map(String::as_str)
    }
}
