//! Serialized FMU states: a self-contained, versioned blob.
//!
//! Layout (integers little-endian):
//!
//! | bytes | content |
//! |---|---|
//! | 8 | magic: `MRDSTATE` for FMI 2.0, `MRDSTAF3` for FMI 3.0 |
//! | 4 | format version ([`FORMAT_VERSION`]; FMI 3.0: [`FMI3_FORMAT_VERSION`]) |
//! | 4 | length g of the GUID |
//! | g | the model GUID (ASCII) |
//! | 8 | length p of the payload |
//! | p | the payload: [`ModelData`] in postcard encoding |
//! | 8 | FNV-1a 64 checksum of all the bytes before it |
//!
//! A blob is accepted only if every field is as expected, the lengths add up to exactly the
//! size given, the checksum matches, the payload decodes completely and the decoded data is
//! consistent ([`ModelData::check_consistent`]). Anything else is an error, never a panic.
//!
//! FMI 3.0 states have a magic and a version sequence of their own (they start at 1, with the
//! payload of FMI 2.0's format 2): an FMI 3.0 instance refuses an FMI 2.0 blob and vice versa,
//! with a message saying so, and each version's formats can evolve on their own.

use super::model_data::{Inconsistency, ModelData, ModelDataV1, ModelDataV2};
use super::state::Api;
use crate::fmi::description::GUID;
use std::fmt;

/// Why a blob was not written or not accepted.
#[derive(Clone, Debug, PartialEq)]
pub enum SnapshotError {
    /// postcard could not encode the data (not expected).
    Encode(String),
    /// The blob ends inside the named field.
    Truncated(&'static str),
    /// Not a blob of this FMU (magic bytes).
    NotAState,
    /// A blob of the other FMI version's FMU (the API whose blob it is).
    OtherApi(Api),
    /// A format version this FMU does not read.
    Version { found: u32, current: u32 },
    /// The GUID is that of another model (`None`: its length already differs).
    OtherModel {
        guid: Option<String>,
        expected: &'static str,
        version: u32,
    },
    /// The lengths in the header do not add up to the blob's size.
    Length { size: usize, announced: u64 },
    /// The checksum does not match.
    Corrupted,
    /// The payload does not decode.
    Undecodable(String),
    /// The payload has bytes after the data.
    TrailingBytes,
    /// The decoded data break an invariant.
    Inconsistent(Inconsistency),
}

impl fmt::Display for SnapshotError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            SnapshotError::Encode(e) => write!(f, "cannot encode the FMU state: {e}"),
            SnapshotError::Truncated(what) => write!(f, "the blob is truncated (in the {what})"),
            SnapshotError::NotAState => {
                write!(f, "not a serialized MRDamper FMU state (wrong magic bytes)")
            }
            SnapshotError::OtherApi(Api::Fmi2) => write!(
                f,
                "a serialized FMI 2.0 FMU state: this instance is the FMI 3.0 FMU"
            ),
            SnapshotError::OtherApi(Api::Fmi3) => write!(
                f,
                "a serialized FMI 3.0 FMU state: this instance is the FMI 2.0 FMU"
            ),
            SnapshotError::Version { found, current } => write!(
                f,
                "serialized FMU state format version {found}, this FMU reads versions 1 to {current}"
            ),
            SnapshotError::OtherModel { guid: None, .. } => {
                write!(f, "the serialized FMU state is of another model (GUID length)")
            }
            SnapshotError::OtherModel {
                guid: Some(guid),
                expected,
                version,
            } => write!(
                f,
                "the serialized FMU state is of another model (GUID {guid}, expected {expected} \
                 for format version {version})"
            ),
            SnapshotError::Length { size, announced } => write!(
                f,
                "the blob has {size} bytes, its header announces {announced} (truncated or padded)"
            ),
            SnapshotError::Corrupted => {
                write!(f, "the serialized FMU state is corrupted (checksum mismatch)")
            }
            SnapshotError::Undecodable(e) => {
                write!(f, "the serialized FMU state cannot be decoded: {e}")
            }
            SnapshotError::TrailingBytes => {
                write!(f, "the serialized FMU state has trailing bytes in its payload")
            }
            SnapshotError::Inconsistent(e) => {
                write!(f, "the serialized FMU state is inconsistent: {e}")
            }
        }
    }
}

/// First bytes of every FMI 2.0 blob.
pub const MAGIC: [u8; 8] = *b"MRDSTATE";
/// First bytes of every FMI 3.0 blob.
pub const MAGIC_FMI3: [u8; 8] = *b"MRDSTAF3";
/// Version of the FMI 3.0 layout and payload; 1: the payload of FMI 2.0 format 2; 2: that of
/// FMI 2.0 format 3.
pub const FMI3_FORMAT_VERSION: u32 = 2;
/// Version of the layout and of the payload's encoding; bump it when `ModelData` (or a core
/// type in it) changes shape, and keep decoding the earlier ones.
///
/// - 1: the paper's identifier only.
/// - 2: the observer bank (docs/model.md §7): `Config` gains the identifier model and the bank's
///   settings, the run the bank's state and the latest sample's voltage.
/// - 3: the Bouc-Wen bank (docs/model.md §8): `Config` gains its settings and v_max, the inputs
///   F_desired, and the banks' states become one enum of the running model's.
pub const FORMAT_VERSION: u32 = 3;

/// The model GUID of the release that wrote FMI 2.0 format 2 and FMI 3.0 format 1 (before the
/// Bouc-Wen bank's variables).
pub const FORMAT_2_GUID: &str = "{7c1f3a52-5d0e-4b8e-9a61-2f4d8c3b9e17}";

/// The model GUID of the release that wrote format 1 (its model description had no bank
/// variables): format-1 blobs carry it.
pub const FORMAT_1_GUID: &str = "{01652e44-c268-4032-b99a-4db0c0dcc28d}";

/// FNV-1a, 64 bit.
pub fn fnv1a(bytes: &[u8]) -> u64 {
    let mut hash: u64 = 0xcbf2_9ce4_8422_2325;
    for &b in bytes {
        hash ^= u64::from(b);
        hash = hash.wrapping_mul(0x0000_0100_0000_01b3);
    }
    hash
}

/// The magic and the current format version of `api`'s blobs.
fn magic_and_version(api: Api) -> ([u8; 8], u32) {
    match api {
        Api::Fmi2 => (MAGIC, FORMAT_VERSION),
        Api::Fmi3 => (MAGIC_FMI3, FMI3_FORMAT_VERSION),
    }
}

/// Serializes `data` into a blob of `api`'s format.
pub fn serialize(data: &ModelData, api: Api) -> Result<Vec<u8>, SnapshotError> {
    let (magic, version) = magic_and_version(api);
    let payload = postcard::to_stdvec(data).map_err(|e| SnapshotError::Encode(e.to_string()))?;
    let guid = GUID.as_bytes();
    let mut blob = Vec::with_capacity(8 + 4 + 4 + guid.len() + 8 + payload.len() + 8);
    blob.extend_from_slice(&magic);
    blob.extend_from_slice(&version.to_le_bytes());
    blob.extend_from_slice(&(guid.len() as u32).to_le_bytes());
    blob.extend_from_slice(guid);
    blob.extend_from_slice(&(payload.len() as u64).to_le_bytes());
    blob.extend_from_slice(&payload);
    let checksum = fnv1a(&blob);
    blob.extend_from_slice(&checksum.to_le_bytes());
    Ok(blob)
}

/// Reads fixed-size fields from the front of a byte slice.
struct Reader<'a> {
    bytes: &'a [u8],
}

impl<'a> Reader<'a> {
    fn take(&mut self, n: usize, what: &'static str) -> Result<&'a [u8], SnapshotError> {
        if self.bytes.len() < n {
            return Err(SnapshotError::Truncated(what));
        }
        let (head, tail) = self.bytes.split_at(n);
        self.bytes = tail;
        Ok(head)
    }

    fn u32(&mut self, what: &'static str) -> Result<u32, SnapshotError> {
        let b = self.take(4, what)?;
        Ok(u32::from_le_bytes(b.try_into().expect("4 bytes")))
    }

    fn u64(&mut self, what: &'static str) -> Result<u64, SnapshotError> {
        let b = self.take(8, what)?;
        Ok(u64::from_le_bytes(b.try_into().expect("8 bytes")))
    }
}

/// The payload shapes of the releases.
#[derive(Clone, Copy)]
enum Shape {
    /// FMI 2.0 format 1.
    V1,
    /// FMI 2.0 format 2, FMI 3.0 format 1.
    V2,
    /// The current formats.
    Current,
}

/// Decodes and checks a blob of `api`'s format.
pub fn deserialize(blob: &[u8], api: Api) -> Result<ModelData, SnapshotError> {
    let mut r = Reader { bytes: blob };
    let (magic, current) = magic_and_version(api);
    let found = r.take(MAGIC.len(), "magic")?;
    if found != magic {
        return Err(match api {
            Api::Fmi3 if found == MAGIC => SnapshotError::OtherApi(Api::Fmi2),
            Api::Fmi2 if found == MAGIC_FMI3 => SnapshotError::OtherApi(Api::Fmi3),
            _ => SnapshotError::NotAState,
        });
    }
    let version = r.u32("format version")?;
    // The payload's shape: FMI 2.0 format 1 is the release before the bank (ModelDataV1);
    // FMI 2.0 format 2 and FMI 3.0 format 1 the release before the Bouc-Wen bank
    // (ModelDataV2).
    let shape = match (api, version) {
        (Api::Fmi2, 1) => Shape::V1,
        (Api::Fmi2, 2) | (Api::Fmi3, 1) => Shape::V2,
        (_, v) if v == current => Shape::Current,
        _ => {
            return Err(SnapshotError::Version {
                found: version,
                current,
            })
        }
    };
    let expected_guid = match shape {
        Shape::V1 => FORMAT_1_GUID,
        Shape::V2 => FORMAT_2_GUID,
        Shape::Current => GUID,
    };
    let other_model = |guid: Option<String>| SnapshotError::OtherModel {
        guid,
        expected: expected_guid,
        version,
    };
    let guid_len = r.u32("GUID length")? as usize;
    if guid_len != expected_guid.len() {
        return Err(other_model(None));
    }
    let guid = r.take(guid_len, "GUID")?;
    if guid != expected_guid.as_bytes() {
        return Err(other_model(Some(
            String::from_utf8_lossy(guid).into_owned(),
        )));
    }
    let payload_len = r.u64("payload length")?;
    let expected_rest = payload_len.checked_add(8);
    if expected_rest != Some(r.bytes.len() as u64) {
        return Err(SnapshotError::Length {
            size: blob.len(),
            announced: (blob.len() - r.bytes.len()) as u64 + payload_len.saturating_add(8),
        });
    }
    let payload = r.take(payload_len as usize, "payload")?;
    let checksum = r.u64("checksum")?;
    if checksum != fnv1a(&blob[..blob.len() - 8]) {
        return Err(SnapshotError::Corrupted);
    }
    let cannot = |e: postcard::Error| SnapshotError::Undecodable(e.to_string());
    let (data, rest): (ModelData, &[u8]) = match shape {
        Shape::V1 => {
            let (data, rest): (ModelDataV1, &[u8]) =
                postcard::take_from_bytes(payload).map_err(cannot)?;
            (data.into(), rest)
        }
        Shape::V2 => {
            let (data, rest): (ModelDataV2, &[u8]) =
                postcard::take_from_bytes(payload).map_err(cannot)?;
            (data.into(), rest)
        }
        Shape::Current => postcard::take_from_bytes(payload).map_err(cannot)?,
    };
    if !rest.is_empty() {
        return Err(SnapshotError::TrailingBytes);
    }
    data.check_consistent()
        .map_err(SnapshotError::Inconsistent)?;
    Ok(data)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fmi::core::logging::Logger;
    use crate::fmi::core::{Api, Instance, State};

    fn running_data() -> ModelData {
        let mut inst = Instance::new(Api::Fmi2, Logger::silent());
        inst.enter_initialization_mode().unwrap();
        inst.set_real(&[0, 1, 2], &[0.004, 0.05, 0.7]).unwrap();
        inst.exit_initialization_mode().unwrap();
        for k in 0..20 {
            inst.do_step(k as f64 * 1e-3, 1e-3).unwrap();
        }
        assert_eq!(inst.data().state, State::StepMode);
        inst.data().clone()
    }

    #[test]
    fn each_fmi_version_reads_its_own_blobs_and_names_the_other() {
        let data = running_data();
        let fmi3 = serialize(&data, Api::Fmi3).unwrap();
        let fmi2 = serialize(&data, Api::Fmi2).unwrap();
        assert_eq!(&fmi3[..8], b"MRDSTAF3");
        assert_eq!(&fmi3[8..12], &FMI3_FORMAT_VERSION.to_le_bytes());
        assert_eq!(deserialize(&fmi3, Api::Fmi3).unwrap(), data);
        // the same payload: only the header differs
        assert_eq!(fmi3[12..fmi3.len() - 8], fmi2[12..fmi2.len() - 8]);
        assert_eq!(
            deserialize(&fmi3, Api::Fmi2).unwrap_err(),
            SnapshotError::OtherApi(Api::Fmi3)
        );
        assert_eq!(
            deserialize(&fmi2, Api::Fmi3).unwrap_err(),
            SnapshotError::OtherApi(Api::Fmi2)
        );
        // FMI 3.0 has no format 3 (that is FMI 2.0's current one)
        let mut relabelled = fmi3.clone();
        relabelled[8..12].copy_from_slice(&3u32.to_le_bytes());
        assert!(matches!(
            deserialize(&relabelled, Api::Fmi3).unwrap_err(),
            SnapshotError::Version {
                found: 3,
                current: 2
            }
        ));
        // a current payload labelled as the previous format is refused (not its GUID)
        let mut relabelled = fmi3.clone();
        relabelled[8..12].copy_from_slice(&1u32.to_le_bytes());
        assert!(matches!(
            deserialize(&relabelled, Api::Fmi3).unwrap_err(),
            SnapshotError::OtherModel { .. }
        ));
    }

    #[test]
    fn round_trip_is_exact() {
        for data in [ModelData::new(), running_data()] {
            let blob = serialize(&data, Api::Fmi2).unwrap();
            assert_eq!(deserialize(&blob, Api::Fmi2).unwrap(), data);
            assert_eq!(serialize(&data, Api::Fmi2).unwrap(), blob, "deterministic");
        }
    }

    /// A state of a run with the observer bank carries the bank (its θ̂, P and observers) and
    /// restores it exactly; the same run continued from the restored state gives the same
    /// numbers.
    #[test]
    fn a_bank_run_round_trips_with_its_bank() {
        let vr = |n: &str| crate::fmi::description::by_name(n).unwrap().vr;
        let mut inst = Instance::new(Api::Fmi2, Logger::silent());
        inst.set_integer(&[vr("identifier_model")], &[2]).unwrap();
        inst.enter_initialization_mode().unwrap();
        inst.set_real(&[0, 1, 2], &[0.004, 0.05, 0.7]).unwrap();
        inst.exit_initialization_mode().unwrap();
        for k in 0..200 {
            let t = k as f64 * 1e-3;
            let (x, xdot) = (0.01 * (27.0 * t).sin(), 0.27 * (27.0 * t).cos());
            inst.set_real(&[0, 1], &[x, xdot]).unwrap();
            inst.do_step(t, 1e-3).unwrap();
        }
        let blob = serialize(inst.data(), Api::Fmi2).unwrap();
        assert_eq!(
            u32::from_le_bytes(blob[8..12].try_into().unwrap()),
            FORMAT_VERSION
        );
        let data = deserialize(&blob, Api::Fmi2).unwrap();
        let bank = data
            .sim
            .as_ref()
            .unwrap()
            .bank()
            .expect("the bank is in the state");
        assert_eq!(bank.samples, 200);
        assert!(bank.theta_scaled.iter().any(|&t| t != 0.0));
        assert_eq!(&data, inst.data());
        // a bank state whose configuration says paper (or the reverse) is refused
        let mut forged = inst.data().clone();
        forged
            .sim
            .as_mut()
            .unwrap()
            .config_mut_for_tests()
            .identifier_model = crate::model::IdentifierModel::Paper;
        assert!(deserialize(&serialize(&forged, Api::Fmi2).unwrap(), Api::Fmi2).is_err());
    }

    #[test]
    fn every_truncation_and_every_bit_flip_is_refused() {
        let blob = serialize(&running_data(), Api::Fmi2).unwrap();
        for n in 0..blob.len() {
            assert!(
                deserialize(&blob[..n], Api::Fmi2).is_err(),
                "truncated to {n}"
            );
        }
        let mut padded = blob.clone();
        padded.push(0);
        assert!(deserialize(&padded, Api::Fmi2).is_err());
        for i in 0..blob.len() {
            for bit in [0, 3, 7] {
                let mut bad = blob.clone();
                bad[i] ^= 1 << bit;
                assert!(
                    deserialize(&bad, Api::Fmi2).is_err(),
                    "flip of bit {bit} in byte {i}"
                );
            }
        }
    }

    #[test]
    fn wrong_version_guid_and_inconsistent_payload_are_refused() {
        let data = running_data();
        let blob = serialize(&data, Api::Fmi2).unwrap();
        let reseal = |mut b: Vec<u8>| {
            let n = b.len() - 8;
            let c = fnv1a(&b[..n]);
            b[n..].copy_from_slice(&c.to_le_bytes());
            b
        };
        let mut future = blob.clone();
        future[8] = FORMAT_VERSION as u8 + 1;
        let e = deserialize(&reseal(future), Api::Fmi2).unwrap_err();
        assert!(matches!(e, SnapshotError::Version { .. }), "{e}");
        // a current payload labelled as format 1 is refused (its GUID is not format 1's)
        let mut relabelled = blob.clone();
        relabelled[8] = 1;
        assert!(deserialize(&reseal(relabelled), Api::Fmi2).is_err());
        let mut other = blob.clone();
        other[17] = if other[17] == b'0' { b'1' } else { b'0' };
        let e = deserialize(&reseal(other), Api::Fmi2).unwrap_err();
        assert!(matches!(e, SnapshotError::OtherModel { .. }), "{e}");
        // a well-sealed blob whose content breaks an invariant
        let mut bad = data.clone();
        bad.config.identifier.forgetting_factor = 7.0;
        let e = deserialize(&serialize(&bad, Api::Fmi2).unwrap(), Api::Fmi2).unwrap_err();
        assert!(matches!(e, SnapshotError::Inconsistent(_)), "{e}");
        let mut bad = data;
        bad.sim = None;
        assert!(deserialize(&serialize(&bad, Api::Fmi2).unwrap(), Api::Fmi2).is_err());
        assert!(deserialize(&[], Api::Fmi2).is_err());
        assert!(deserialize(&[0xff; 200], Api::Fmi2).is_err());
    }

    /// Regression (found by the call-sequence fuzzer): a state taken before
    /// fmi2ExitInitializationMode with β > γ (allowed until then, checked at exit) serialized
    /// but was refused when deserialized ("inconsistent"), as was one with c0a = c1a = 0.
    #[test]
    fn states_before_initialization_need_not_satisfy_the_cross_parameter_rules() {
        let vr = |n: &str| crate::fmi::description::by_name(n).unwrap().vr;
        for (names, values) in [
            (vec!["beta"], vec![3.63e6]),
            (vec!["c0a", "c1a"], vec![0.0, 0.0]),
            (vec!["beta", "gamma"], vec![-2.0, 1.0]),
        ] {
            for init_mode in [false, true] {
                let mut inst = Instance::new(Api::Fmi2, Logger::silent());
                if init_mode {
                    inst.enter_initialization_mode().unwrap();
                }
                let vrs: Vec<u32> = names.iter().map(|n| vr(n)).collect();
                inst.set_real(&vrs, &values).unwrap();
                let blob = serialize(inst.data(), Api::Fmi2).unwrap();
                assert_eq!(
                    &deserialize(&blob, Api::Fmi2).unwrap(),
                    inst.data(),
                    "{names:?}"
                );
            }
        }
        // each value must still be in its own range, and once a run exists all the rules hold
        let mut bad = ModelData::new();
        bad.config.plant.n = 0.5;
        assert!(deserialize(&serialize(&bad, Api::Fmi2).unwrap(), Api::Fmi2).is_err());
        let mut bad = ModelData::new();
        bad.config.identifier.excitation_min = -1.0;
        assert!(deserialize(&serialize(&bad, Api::Fmi2).unwrap(), Api::Fmi2).is_err());
        let mut bad = running_data();
        bad.config.plant.beta = 2.0 * bad.config.plant.gamma;
        assert!(deserialize(&serialize(&bad, Api::Fmi2).unwrap(), Api::Fmi2).is_err());
    }

    #[test]
    fn fnv1a_known_values() {
        assert_eq!(fnv1a(b""), 0xcbf29ce484222325);
        assert_eq!(fnv1a(b"a"), 0xaf63dc4c8601ec8c);
        assert_eq!(fnv1a(b"foobar"), 0x85944171f73967e8);
    }
}

/// States serialized by earlier releases must still be accepted (a promise of the interface:
/// an FMU state saved by an earlier version must still load). The fixtures were written by the
/// release before the observer bank (format version 1) from the runs rebuilt here; the current
/// code must decode each into exactly the data the same calls give now.
#[cfg(test)]
mod earlier_releases {
    use super::*;
    use crate::fmi::core::logging::Logger;
    use crate::fmi::core::{Api, Instance};

    fn vr(name: &str) -> u32 {
        crate::fmi::description::by_name(name).unwrap().vr
    }

    /// Instantiated, with λ and σ2 changed.
    fn instantiated() -> ModelData {
        let mut inst = Instance::new(Api::Fmi2, Logger::silent());
        inst.set_real(&[vr("lambda"), vr("sigma2")], &[0.998, 2100.0])
            .unwrap();
        inst.data().clone()
    }

    /// The `spencer1997` plant after 0.5 s of experiment 1 at 1 ms.
    fn running() -> ModelData {
        // the FMU's own time as the communication point: the release that wrote the format-1
        // fixture kept its sum of the step sizes (0.5000000000000003 s after 500 steps of 1 ms)
        // where it now takes the master's t (0.5 s); the data must agree bit for bit
        running_with(|_| {}, true)
    }

    /// `running()` with the observer bank (identifier_model = 2, bank_P0 = 50), stepped from
    /// the master's t.
    fn running_bank() -> ModelData {
        running_with(
            |inst| {
                inst.set_integer(&[vr("identifier_model")], &[2]).unwrap();
                inst.set_real(&[vr("bank_P0")], &[50.0]).unwrap();
            },
            false,
        )
    }

    /// The `spencer1997` plant, `configure`d, after 0.5 s of experiment 1 at 1 ms, each step
    /// from the FMU's own time (`own_time`) or from the master's k·h.
    fn running_with(configure: fn(&mut Instance), own_time: bool) -> ModelData {
        let mut inst = Instance::new(Api::Fmi2, Logger::silent());
        let p = crate::model::Preset::Spencer1997.parameters();
        for n in crate::model::PlantParameters::NAMES {
            inst.set_real(&[vr(n)], &[p.get(n).unwrap()]).unwrap();
        }
        configure(&mut inst);
        inst.enter_initialization_mode().unwrap();
        let io = [vr("x"), vr("xdot"), vr("v")];
        let inputs = crate::model::scenario::paper_exp1::inputs;
        let i = inputs(0.0);
        inst.set_real(&io, &[i.x, i.xdot, i.v]).unwrap();
        inst.exit_initialization_mode().unwrap();
        for k in 0..500 {
            let t = k as f64 * 1e-3;
            let i = inputs(t);
            inst.set_real(&io, &[i.x, i.xdot, i.v]).unwrap();
            let from = if own_time { inst.data().time() } else { t };
            inst.do_step(from, 1e-3).unwrap();
        }
        inst.data().clone()
    }

    #[test]
    fn version_1_states_decode_to_the_same_data() {
        for (file, expected) in [
            ("fmu_state_v1_instantiated.bin", instantiated()),
            ("fmu_state_v1_running.bin", running()),
        ] {
            let path = format!("{}/tests/fixtures/{file}", env!("CARGO_MANIFEST_DIR"));
            let blob = std::fs::read(&path).unwrap_or_else(|e| panic!("{path}: {e}"));
            assert_eq!(
                u32::from_le_bytes(blob[8..12].try_into().unwrap()),
                1,
                "{file}"
            );
            let data = deserialize(&blob, Api::Fmi2).unwrap_or_else(|e| panic!("{file}: {e}"));
            assert_eq!(data, expected, "{file}");
        }
    }
    /// The release of 2026-12-22 (FMI 2.0 format 2 and FMI 3.0 format 1, before the Bouc-Wen
    /// bank of docs/model.md §8) wrote these fixtures from the runs rebuilt here; the current
    /// code must decode each into exactly the data the same calls give now. With
    /// `MRDAMPER_BLESS=1` a missing fixture is written (only ever by the release whose format
    /// it is).
    #[test]
    fn states_of_the_release_before_the_bouc_wen_bank_decode_to_the_same_data() {
        for (file, api, version, expected) in [
            (
                "fmu_state_v2_instantiated.bin",
                Api::Fmi2,
                2,
                instantiated(),
            ),
            ("fmu_state_v2_running.bin", Api::Fmi2, 2, running()),
            (
                "fmu_state_v2_running_bank.bin",
                Api::Fmi2,
                2,
                running_bank(),
            ),
            (
                "fmu_state_fmi3_v1_running_bank.bin",
                Api::Fmi3,
                1,
                running_bank(),
            ),
        ] {
            let path = format!("{}/tests/fixtures/{file}", env!("CARGO_MANIFEST_DIR"));
            if std::env::var_os("MRDAMPER_BLESS").is_some() && !std::path::Path::new(&path).exists()
            {
                std::fs::write(&path, serialize(&expected, api).unwrap()).unwrap();
            }
            let blob = std::fs::read(&path).unwrap_or_else(|e| panic!("{path}: {e}"));
            assert_eq!(
                u32::from_le_bytes(blob[8..12].try_into().unwrap()),
                version,
                "{file}"
            );
            let data = deserialize(&blob, api).unwrap_or_else(|e| panic!("{file}: {e}"));
            assert_eq!(data, expected, "{file}");
        }
    }
}
