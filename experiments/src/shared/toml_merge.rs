//! TOML table merge: a scheme's `controller` fragment over the base
//! scenario's `[controller]`.

use toml::{Table, Value};

/// Merges `over` into `base`: a table merges key by key into a table of the
/// same key, except a table with a `kind` key (a tagged choice such as
/// `formulation = { kind = "prioritized" }`), which replaces the base's
/// whole (the base's keys may belong to another kind); anything else replaces.
pub fn merge(base: &mut Table, over: &Table) {
    for (key, value) in over {
        match (base.get_mut(key), value) {
            (Some(Value::Table(b)), Value::Table(o)) if !o.contains_key("kind") => merge(b, o),
            _ => {
                base.insert(key.clone(), value.clone());
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn table(text: &str) -> Table {
        text.parse().unwrap()
    }

    #[test]
    fn tables_merge_key_by_key() {
        let mut base =
            table("[solver]\nkind = \"a\"\n[solver.settings.a]\nx = 1\n[outer_loop]\nkp = 2\n");
        merge(&mut base, &table("[solver.settings.a]\ny = 3\n"));
        assert_eq!(base["solver"]["kind"].as_str(), Some("a"));
        assert_eq!(base["solver"]["settings"]["a"]["x"].as_integer(), Some(1));
        assert_eq!(base["solver"]["settings"]["a"]["y"].as_integer(), Some(3));
        assert_eq!(base["outer_loop"]["kp"].as_integer(), Some(2));
    }

    #[test]
    fn a_tagged_table_replaces_the_base() {
        let mut base =
            table("[formulation]\nkind = \"weighted-joint-space\"\nweights = { arm = 1 }\n");
        merge(
            &mut base,
            &table("formulation = { kind = \"task-space\", mu = 0.1 }"),
        );
        let f = base["formulation"].as_table().unwrap();
        assert_eq!(f.len(), 2);
        assert_eq!(f["kind"].as_str(), Some("task-space"));
    }
}
