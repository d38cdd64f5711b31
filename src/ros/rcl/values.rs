//! A parameter's value: read from command-line text as ROS 2 reads `-p`
//! values, and to and from the Rust types the nodes keep.

use ros2_client::ParameterValue;

use crate::ros::error::ArgsError;

/// A parameter value as ROS 2 reads `-p` values (YAML scalars and flat
/// lists): booleans, integers, doubles, `[a, b]` arrays, else a string.
pub fn parse_value(v: &str) -> ParameterValue {
    let v = v.trim();
    if let Some(inner) = v.strip_prefix('[').and_then(|s| s.strip_suffix(']')) {
        let items: Vec<&str> = inner
            .split(',')
            .map(str::trim)
            .filter(|s| !s.is_empty())
            .collect();
        let scalars: Vec<ParameterValue> = items.iter().map(|s| parse_value(s)).collect();
        if !scalars.is_empty()
            && scalars
                .iter()
                .all(|s| matches!(s, ParameterValue::Boolean(_)))
        {
            return ParameterValue::BooleanArray(
                scalars
                    .iter()
                    .map(|s| matches!(s, ParameterValue::Boolean(true)))
                    .collect(),
            );
        }
        if !scalars.is_empty()
            && scalars
                .iter()
                .all(|s| matches!(s, ParameterValue::Integer(_)))
        {
            return ParameterValue::IntegerArray(
                scalars
                    .iter()
                    .filter_map(|s| match s {
                        ParameterValue::Integer(i) => Some(*i),
                        _ => None,
                    })
                    .collect(),
            );
        }
        if !scalars.is_empty()
            && scalars
                .iter()
                .all(|s| matches!(s, ParameterValue::Integer(_) | ParameterValue::Double(_)))
        {
            return ParameterValue::DoubleArray(
                scalars
                    .iter()
                    .filter_map(|s| match s {
                        ParameterValue::Integer(i) => Some(*i as f64),
                        ParameterValue::Double(d) => Some(*d),
                        _ => None,
                    })
                    .collect(),
            );
        }
        return ParameterValue::StringArray(items.iter().map(|s| unquote(s).to_string()).collect());
    }
    match v.to_ascii_lowercase().as_str() {
        "true" => return ParameterValue::Boolean(true),
        "false" => return ParameterValue::Boolean(false),
        _ => {}
    }
    if let Ok(i) = v.parse::<i64>() {
        return ParameterValue::Integer(i);
    }
    if let Ok(d) = v.parse::<f64>() {
        return ParameterValue::Double(d);
    }
    ParameterValue::String(unquote(v).to_string())
}

fn unquote(s: &str) -> &str {
    for q in ['"', '\''] {
        if let Some(inner) = s.strip_prefix(q).and_then(|t| t.strip_suffix(q)) {
            return inner;
        }
    }
    s
}

/// A typed read of one parameter; the error names it and what it wanted.
pub trait FromParameter: Sized {
    /// The value `v`, or why it is not one.
    fn from_parameter(name: &str, v: &ParameterValue) -> Result<Self, ArgsError>;
}

fn wrong(name: &str, want: &str, v: &ParameterValue) -> ArgsError {
    ArgsError::new(
        name,
        format!("parameter `{name}` must be {want}, got {v:?}"),
    )
}

impl FromParameter for f64 {
    fn from_parameter(name: &str, v: &ParameterValue) -> Result<Self, ArgsError> {
        match v {
            ParameterValue::Double(d) if d.is_finite() => Ok(*d),
            ParameterValue::Integer(i) => Ok(*i as f64),
            _ => Err(wrong(name, "a finite number", v)),
        }
    }
}

impl FromParameter for bool {
    fn from_parameter(name: &str, v: &ParameterValue) -> Result<Self, ArgsError> {
        match v {
            ParameterValue::Boolean(b) => Ok(*b),
            _ => Err(wrong(name, "true or false", v)),
        }
    }
}

impl FromParameter for u32 {
    fn from_parameter(name: &str, v: &ParameterValue) -> Result<Self, ArgsError> {
        match v {
            ParameterValue::Integer(i) if (0..=i64::from(u32::MAX)).contains(i) => Ok(*i as u32),
            _ => Err(wrong(name, "a non-negative integer", v)),
        }
    }
}

impl FromParameter for i64 {
    fn from_parameter(name: &str, v: &ParameterValue) -> Result<Self, ArgsError> {
        match v {
            ParameterValue::Integer(i) => Ok(*i),
            _ => Err(wrong(name, "an integer", v)),
        }
    }
}

impl FromParameter for String {
    fn from_parameter(name: &str, v: &ParameterValue) -> Result<Self, ArgsError> {
        match v {
            ParameterValue::String(s) => Ok(s.clone()),
            _ => Err(wrong(name, "a string", v)),
        }
    }
}

impl FromParameter for Vec<String> {
    fn from_parameter(name: &str, v: &ParameterValue) -> Result<Self, ArgsError> {
        match v {
            ParameterValue::StringArray(s) => Ok(s.clone()),
            ParameterValue::String(s) => Ok(s
                .split(',')
                .map(|t| t.trim().to_string())
                .filter(|t| !t.is_empty())
                .collect()),
            _ => Err(wrong(name, "a list of names", v)),
        }
    }
}

/// The value a typed parameter takes on the wire.
pub trait ToParameter {
    /// `self` as a parameter value.
    fn to_parameter(&self) -> ParameterValue;
}

impl ToParameter for f64 {
    fn to_parameter(&self) -> ParameterValue {
        ParameterValue::Double(*self)
    }
}
impl ToParameter for bool {
    fn to_parameter(&self) -> ParameterValue {
        ParameterValue::Boolean(*self)
    }
}
impl ToParameter for u32 {
    fn to_parameter(&self) -> ParameterValue {
        ParameterValue::Integer(i64::from(*self))
    }
}
impl ToParameter for i64 {
    fn to_parameter(&self) -> ParameterValue {
        ParameterValue::Integer(*self)
    }
}
impl ToParameter for String {
    fn to_parameter(&self) -> ParameterValue {
        ParameterValue::String(self.clone())
    }
}
impl ToParameter for Vec<String> {
    fn to_parameter(&self) -> ParameterValue {
        ParameterValue::StringArray(self.clone())
    }
}
