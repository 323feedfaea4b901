//! The one list of builds and what each takes: its name, its settings table in scenario files
//! and how it is made. Scenario files, `simulate --engine`, the studies and every message that
//! lists the builds read it, so a new build is its own file in `engine/` (its settings type and
//! [`Entry`]) plus its line in [`super::BUILDS`].

use super::analytic::Fault;
use super::{BuildError, Engine};
use crate::vehicle::Vehicle;
use serde::de::{DeserializeOwned, IgnoredAny};
use serde::Deserialize;
use std::any::Any;
use std::collections::BTreeMap;
use std::path::Path;
use toml::de::{DeTable, DeValue, ValueDeserializer};
use toml::Spanned;

/// Settings that override what scenario files say, for studies that vary one thing.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Overrides {
    /// A deliberate fault (the mutation self-test), taken by the build it names
    /// ([`Fault::build`]) and ignored by the others.
    pub fault: Option<Fault>,
    /// The multibody build's substeps per physics step (convergence studies).
    pub substeps: Option<usize>,
    /// Whether the multibody build extrapolates (convergence studies run it raw).
    pub extrapolate: Option<bool>,
}

impl Overrides {
    /// The fault the build `name` takes: the overrides' fault if it names that build.
    pub fn fault_for(&self, name: &str) -> Option<Fault> {
        self.fault.filter(|f| f.build() == name)
    }
}

/// Where a kind of build is configured in a scenario file.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Table {
    /// Nowhere: the one build of the entry's name takes no settings.
    None,
    /// `[NAME]`, optional: the one build of the entry's name, with its defaults when absent.
    One,
    /// `[NAME.BUILD]`: one build per table, named by it (`[external.matlab]` is the build
    /// `matlab`); none unless declared.
    Named,
}

/// One kind of build in the registry.
#[derive(Debug)]
pub(crate) struct Entry {
    /// The build's name ([`Table::None`], [`Table::One`]) or the table its builds are declared
    /// in ([`Table::Named`]).
    pub name: &'static str,
    pub table: Table,
    /// Reads the settings from the build's table (an empty table when a [`Table::One`] is
    /// absent or the build has [`Table::None`]): usually [`read`] of the build's settings type.
    pub settings: fn(ValueDeserializer<'_>) -> Result<Box<dyn BuildSettings>, toml::de::Error>,
    /// Whether the build runs every car linearised at static equilibrium (`Vehicle::linearised`)
    /// rather than the parts it is given. Against such a build, a car with nonlinear parts is a
    /// linearisation check, not an equation check (`harness::check_of`). A build not known to be
    /// linear (an external command, an FMU) is not, unless its settings say so
    /// ([`BuildSettings::linear`]).
    pub linear: bool,
}

/// Reads settings of type `T` from a build's table.
pub fn read<T: BuildSettings + DeserializeOwned>(
    table: ValueDeserializer<'_>,
) -> Result<Box<dyn BuildSettings>, toml::de::Error> {
    Ok(Box::new(T::deserialize(table)?))
}

/// One build's settings, as its table gives them: what the registry asks of every build.
pub(crate) trait BuildSettings: Any + std::fmt::Debug + Send + Sync {
    /// The rules the types do not carry: the key at fault within the build's table and the rule.
    fn check(&self) -> Result<(), (&'static str, String)> {
        Ok(())
    }

    /// The rule a scenario's output step `dt` must meet when the scenario runs this build.
    fn check_step(&self, _dt: f64) -> Result<(), StepRule> {
        Ok(())
    }

    /// The build `name`, relative paths resolving against `dir` (the scenario's folder).
    fn engine(
        &self,
        name: &str,
        dir: &Path,
        overrides: &Overrides,
    ) -> Result<Box<dyn Engine>, BuildError>;

    /// The build's numerical step that the comparison's tolerances scale with, s: 0 for a build
    /// whose step error needs no budget.
    fn step(&self, _overrides: &Overrides) -> f64 {
        0.0
    }

    /// The build's numerical error on `vehicle`, as an NRMSE, that the comparison's tolerances
    /// add to their budget (`compare::error_budget`): 0 for a build that solves its equations to
    /// rounding ([`BuildSettings::exact`]), else the allowance for an error nobody measured
    /// (`compare::UNMEASURED_ERROR`) unless the build measures or declares its own.
    fn numerical_error(&self, _overrides: &Overrides, _vehicle: &Vehicle) -> f64 {
        if self.exact() {
            0.0
        } else {
            crate::compare::UNMEASURED_ERROR
        }
    }

    /// Whether the build solves its equations to rounding (an exact discretisation, located
    /// events): when three builds are compared it stands for the exact geometry
    /// ([`Catalogue::role`]).
    fn exact(&self) -> bool {
        false
    }

    /// The fixed step the build integrates at, if it has one, s: `simulate` outputs at it unless
    /// told otherwise, and the car's fastest mode must be sampled by it.
    fn fixed_step(&self) -> Option<f64> {
        None
    }

    /// The code from outside twincar this build runs (a command, an FMU), as the consent rule
    /// shows it (`external::consent`); None for twincar's own builds.
    fn foreign_code(&self) -> Option<Vec<String>> {
        None
    }

    /// Whether these settings make a build of a kind not linear ([`Entry::linear`]) one that
    /// runs every car linearised: an FMU twincar exported is the analytic car.
    fn linear(&self) -> bool {
        false
    }

    /// The settings as run, for reports (unused for a build with [`Table::None`]).
    fn json(&self) -> serde_json::Value {
        serde_json::Value::Null
    }

    fn clone_box(&self) -> Box<dyn BuildSettings>;
}

impl Clone for Box<dyn BuildSettings> {
    fn clone(&self) -> Self {
        self.clone_box()
    }
}

/// A scenario's list of builds that a catalogue refuses.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum BuildListError {
    #[error(transparent)]
    Unknown(#[from] UnknownBuild),
    #[error("`{0}` is named twice")]
    Twice(String),
}

/// A scenario output step a build cannot run, in words that follow the key `dt`.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum StepRule {
    /// The build outputs at its own physics instants and interpolates none.
    #[error(
        "must be a whole multiple of the {build} step `{key}` = {step} s, got {dt} s \
         (the {build} build outputs at its physics instants and interpolates none)"
    )]
    NotAMultiple {
        build: &'static str,
        key: &'static str,
        step: f64,
        dt: f64,
    },
}

/// A build name no entry and no declared table gives.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub(crate) struct UnknownBuild {
    pub name: String,
    /// Every build that could be named, nearest to `name` first.
    pub known: Vec<String>,
    /// The tables a build of this name could be declared in.
    pub(crate) declare: Vec<&'static str>,
}

impl std::fmt::Display for UnknownBuild {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "unknown build `{}`: the builds are {} (nearest first)",
            self.name,
            self.known.join(", ")
        )?;
        for table in &self.declare {
            write!(f, ", or declare [{table}.{}]", self.name)?;
        }
        Ok(())
    }
}

/// Why a scenario's build tables were refused.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub(crate) enum SettingsError {
    /// The table does not parse as the build's settings (toml's message and place).
    #[error(transparent)]
    Toml(#[from] toml::de::Error),
    /// A rule of the settings: the scenario key at fault (`multibody.substeps`) and the rule.
    #[error("key `{key}`: {rule}")]
    Rule { key: String, rule: String },
}

/// The kinds that are one build of their own name.
fn singles(entries: &'static [Entry]) -> impl Iterator<Item = &'static Entry> {
    entries.iter().filter(|e| e.table != Table::Named)
}

/// The build of this name that needs no declaration (`analytic`, `multibody`, …).
pub fn entry(name: &str) -> Option<&'static Entry> {
    singles(super::BUILDS).find(|e| e.name == name)
}

/// The names of the builds that need no declaration, in the registry's order: what `simulate
/// --engine` takes.
pub fn names() -> Vec<&'static str> {
    singles(super::BUILDS).map(|e| e.name).collect()
}

/// The build `name` with its default settings.
pub(crate) fn default_engine(name: &str) -> Result<Box<dyn Engine>, BuildError> {
    let fail = |message: String| BuildError::Failed {
        build: name.to_string(),
        message,
    };
    let entry = entry(name).ok_or_else(|| fail("no such build".into()))?;
    (entry.settings)(empty())
        .map_err(|e| fail(e.message().to_string()))?
        .engine(name, Path::new("."), &Overrides::default())
}

/// The settings of the build `name` from its table's keys, checked (`simulate` writes its flags
/// as such a table). A key at fault is reported as it is named in `table`.
pub(crate) fn configure(
    name: &str,
    table: &toml::Table,
) -> Result<Box<dyn BuildSettings>, SettingsError> {
    let text = toml::to_string(&toml::Value::Table(table.clone()))
        .map_err(|e| <toml::de::Error as serde::de::Error>::custom(e.to_string()))?;
    let entry = entry(name).ok_or_else(|| SettingsError::Rule {
        key: name.to_string(),
        rule: "no such build".into(),
    })?;
    let mut doc = DeTable::parse(&text)?;
    let value = Spanned::new(doc.span(), DeValue::Table(std::mem::take(doc.get_mut())));
    let settings = (entry.settings)(ValueDeserializer::from(value))?;
    settings
        .check()
        .map_err(|(key, rule)| SettingsError::Rule {
            key: key.to_string(),
            rule,
        })?;
    Ok(settings)
}

fn empty<'i>() -> ValueDeserializer<'i> {
    ValueDeserializer::from(Spanned::new(0..0, DeValue::Table(DeTable::new())))
}

/// One build a scenario can name, with its settings.
#[derive(Debug, Clone)]
struct Configured {
    name: String,
    entry: &'static Entry,
    settings: Box<dyn BuildSettings>,
}

/// The builds one scenario can name: every build that needs no declaration, and each one its
/// file declares in a [`Table::Named`] table, each with its settings.
#[derive(Debug, Clone)]
pub struct Catalogue {
    entries: &'static [Entry],
    builds: Vec<Configured>,
}

impl Catalogue {
    /// Takes the tables of `entries` out of a scenario's top-level table `doc` and reads and
    /// checks them; what is left is the scenario's own keys.
    pub(crate) fn read(
        doc: &mut DeTable<'_>,
        entries: &'static [Entry],
    ) -> Result<Catalogue, SettingsError> {
        let mut builds: Vec<Configured> = Vec::new();
        // The builds of their own name first, so that a declared build taking one of their
        // names is the one refused.
        let (named, singles): (Vec<&Entry>, Vec<&Entry>) =
            entries.iter().partition(|e| e.table == Table::Named);
        for entry in singles.into_iter().chain(named) {
            let table = match entry.table {
                Table::None => None,
                Table::One | Table::Named => doc.remove(entry.name),
            };
            let tables = match (entry.table, table) {
                (Table::Named, None) => Vec::new(),
                (Table::Named, Some(value)) => named_tables(value)?,
                (_, table) => vec![(entry.name.to_string(), table)],
            };
            for (name, table) in tables {
                let key = match entry.table {
                    Table::Named => format!("{}.{name}", entry.name),
                    _ => entry.name.to_string(),
                };
                if let Some(other) = builds.iter().find(|b| b.name == name) {
                    let rule = match other.entry.table {
                        Table::Named => {
                            format!("`{name}` is also declared as [{}.{name}]", other.entry.name)
                        }
                        _ => format!(
                            "an {} build cannot take the name of an internal one",
                            entry.name
                        ),
                    };
                    return Err(SettingsError::Rule { key, rule });
                }
                let settings = (entry.settings)(table.map_or_else(empty, ValueDeserializer::from))?;
                settings.check().map_err(|(k, rule)| SettingsError::Rule {
                    key: format!("{key}.{k}"),
                    rule,
                })?;
                builds.push(Configured {
                    name,
                    entry,
                    settings,
                });
            }
        }
        Ok(Catalogue { entries, builds })
    }

    fn get(&self, name: &str) -> Option<&Configured> {
        self.builds.iter().find(|b| b.name == name)
    }

    /// Every name in `builds` is a build of this catalogue, named once.
    pub(crate) fn check_builds(&self, builds: &[String]) -> Result<(), BuildListError> {
        for (i, b) in builds.iter().enumerate() {
            if self.get(b).is_none() {
                return Err(self.unknown(b).into());
            }
            if builds[..i].contains(b) {
                return Err(BuildListError::Twice(b.clone()));
            }
        }
        Ok(())
    }

    /// The error for a name no build has: every name, nearest first, and where it could be
    /// declared.
    fn unknown(&self, name: &str) -> UnknownBuild {
        let mut known: Vec<String> = self.builds.iter().map(|b| b.name.clone()).collect();
        // Stable: names as far from `name` keep the registry's order.
        known.sort_by_key(|k| edit_distance(k, name));
        UnknownBuild {
            name: name.to_string(),
            known,
            declare: self
                .entries
                .iter()
                .filter(|e| e.table == Table::Named)
                .map(|e| e.name)
                .collect(),
        }
    }

    /// The rules the scenario's output step `dt` must meet for `builds`.
    pub(crate) fn check_step(&self, builds: &[String], dt: f64) -> Result<(), StepRule> {
        builds
            .iter()
            .filter_map(|b| self.get(b))
            .try_for_each(|b| b.settings.check_step(dt))
    }

    /// The build `name` as this catalogue configures it, `dir` its scenario's folder.
    pub fn engine(
        &self,
        name: &str,
        dir: &Path,
        overrides: &Overrides,
    ) -> Result<Box<dyn Engine>, BuildError> {
        let build = self.get(name).ok_or_else(|| BuildError::Failed {
            build: name.to_string(),
            message: "no such build".into(),
        })?;
        build.settings.engine(name, dir, overrides)
    }

    /// The numerical step of the build `name` that the tolerances scale with (see
    /// [`BuildSettings::step`]); 0 for an unknown name.
    pub fn step(&self, name: &str, overrides: &Overrides) -> f64 {
        self.get(name).map_or(0.0, |b| b.settings.step(overrides))
    }

    /// The foreign code the build `name` runs ([`BuildSettings::foreign_code`]).
    pub(crate) fn foreign_code(&self, name: &str) -> Option<Vec<String>> {
        self.get(name)?.settings.foreign_code()
    }

    /// The numerical error of the build `name` on `vehicle` (see
    /// [`BuildSettings::numerical_error`]); 0 for an unknown name.
    pub fn numerical_error(&self, name: &str, overrides: &Overrides, vehicle: &Vehicle) -> f64 {
        self.get(name)
            .map_or(0.0, |b| b.settings.numerical_error(overrides, vehicle))
    }

    /// The kind of the build `name`: its registry entry's name (`fmu` for a `[fmu.NAME]` build);
    /// `None` for an unknown name.
    pub fn kind(&self, name: &str) -> Option<&'static str> {
        Some(self.get(name)?.entry.name)
    }

    /// Whether the build `name` solves its equations to rounding ([`BuildSettings::exact`]);
    /// false for an unknown name.
    pub fn is_exact(&self, name: &str) -> bool {
        self.get(name).is_some_and(|b| b.settings.exact())
    }

    /// What the build `name` stands for when three builds are compared: the linear model's
    /// equations, the exact finite-rotation geometry, or a numerical solution.
    pub fn role(&self, name: &str) -> crate::compare::attribution::Role {
        use crate::compare::attribution::Role;
        match (self.is_linear(name), self.is_exact(name)) {
            (true, _) => Role::Equations,
            (false, true) => Role::Geometry,
            (false, false) => Role::Numerics,
        }
    }

    /// Whether the build `name` runs every car linearised ([`Entry::linear`], or its settings'
    /// [`BuildSettings::linear`]); false for an unknown name.
    pub fn is_linear(&self, name: &str) -> bool {
        self.get(name)
            .is_some_and(|b| b.entry.linear || b.settings.linear())
    }

    /// The settings of the build `name` if they are of type `T`.
    pub(crate) fn settings<T: BuildSettings>(&self, name: &str) -> Option<&T> {
        let settings: &dyn Any = self.get(name)?.settings.as_ref();
        settings.downcast_ref()
    }

    /// Every build's settings of type `T`, to change them (`check --keep-work`).
    pub(crate) fn settings_mut<T: BuildSettings>(&mut self) -> impl Iterator<Item = &mut T> {
        self.builds.iter_mut().filter_map(|b| {
            let settings: &mut dyn Any = b.settings.as_mut();
            settings.downcast_mut()
        })
    }

    /// Every table's settings for reports: `[NAME]` under its name, the builds of a
    /// [`Table::Named`] by name under their table's (present even when none is declared).
    pub fn json(&self) -> serde_json::Map<String, serde_json::Value> {
        let mut out = serde_json::Map::new();
        for entry in self.entries {
            let mine = self.builds.iter().filter(|b| std::ptr::eq(b.entry, entry));
            match entry.table {
                Table::None => {}
                Table::One => out.extend(mine.map(|b| (b.name.clone(), b.settings.json()))),
                Table::Named => {
                    let named = mine.map(|b| (b.name.clone(), b.settings.json())).collect();
                    out.insert(entry.name.to_string(), serde_json::Value::Object(named));
                }
            }
        }
        out
    }
}

/// The builds of a [`Table::Named`] table, by name; a value that is not a table gets serde's own
/// message at its place.
fn named_tables<'i>(
    value: Spanned<DeValue<'i>>,
) -> Result<Vec<(String, Option<Spanned<DeValue<'i>>>)>, toml::de::Error> {
    let span = value.span();
    match value.into_inner() {
        DeValue::Table(t) => Ok(t
            .into_iter()
            .map(|(k, v)| (k.into_inner().into_owned(), Some(v)))
            .collect()),
        other => {
            BTreeMap::<String, IgnoredAny>::deserialize(ValueDeserializer::from(Spanned::new(
                span, other,
            )))?;
            Ok(Vec::new())
        }
    }
}

/// Levenshtein distance in characters: how far a misspelt build name is from each known one.
pub(crate) fn edit_distance(a: &str, b: &str) -> usize {
    let b: Vec<char> = b.chars().collect();
    let mut row: Vec<usize> = (0..=b.len()).collect();
    for (i, ca) in a.chars().enumerate() {
        let mut diagonal = row[0];
        row[0] = i + 1;
        for (j, &cb) in b.iter().enumerate() {
            let next = (diagonal + usize::from(ca != cb))
                .min(row[j] + 1)
                .min(row[j + 1] + 1);
            diagonal = row[j + 1];
            row[j + 1] = next;
        }
    }
    row[b.len()]
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::engine::external::ExternalSettings;
    use crate::engine::BUILDS;

    fn catalogue(text: &str, entries: &'static [Entry]) -> Result<Catalogue, SettingsError> {
        let mut doc = DeTable::parse(text).unwrap();
        Catalogue::read(doc.get_mut(), entries)
    }

    #[test]
    fn every_registered_build_constructs_under_its_own_name() {
        for name in names() {
            assert_eq!(default_engine(name).unwrap().name(), name);
        }
        let declared = "[external.mine]\ncommand = [\"true\"]\n";
        let c = catalogue(declared, BUILDS).unwrap();
        for name in names().into_iter().chain(["mine"]) {
            let build = c.engine(name, Path::new("."), &Overrides::default());
            assert_eq!(build.unwrap().name(), name);
        }
    }

    #[test]
    fn names_are_unique() {
        let all: Vec<&str> = BUILDS.iter().map(|e| e.name).collect();
        for (i, n) in all.iter().enumerate() {
            assert!(!all[..i].contains(n), "`{n}` registered twice");
        }
    }

    #[test]
    fn an_unknown_name_lists_every_build_nearest_first() {
        let c = catalogue("[external.matlab]\ncommand = [\"m\"]\n", BUILDS).unwrap();
        let e = c
            .check_builds(&["multibdy".into()])
            .unwrap_err()
            .to_string();
        // One letter from `multibody`, six from `matlab`, more from the others.
        assert!(
            e.starts_with("unknown build `multibdy`: the builds are multibody, matlab, "),
            "{e}"
        );
        for name in names() {
            assert!(e.contains(name), "{e}");
        }
        assert!(
            e.ends_with(", or declare [external.multibdy], or declare [fmu.multibdy]"),
            "{e}"
        );
    }

    #[test]
    fn a_name_is_one_build_across_kinds() {
        static TWO_KINDS: &[Entry] = &[
            crate::engine::analytic::ENTRY,
            crate::engine::external::ENTRY,
            Entry {
                name: "fmu",
                table: Table::Named,
                settings: read::<ExternalSettings>,
                linear: false,
            },
        ];
        let text = "[external.x]\ncommand = [\"a\"]\n[fmu.x]\ncommand = [\"b\"]\n";
        assert_eq!(
            catalogue(text, TWO_KINDS).unwrap_err(),
            SettingsError::Rule {
                key: "fmu.x".into(),
                rule: "`x` is also declared as [external.x]".into()
            }
        );
        let clash = catalogue("[external.analytic]\ncommand = [\"a\"]\n", TWO_KINDS);
        assert!(
            matches!(clash, Err(SettingsError::Rule { key, .. }) if key == "external.analytic")
        );
    }
}
