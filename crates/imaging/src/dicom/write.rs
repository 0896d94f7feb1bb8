//! Writing a [`Volume`] as a DICOM CT Image Storage series, one file per slice.

use std::path::Path;

use dicom_core::value::PrimitiveValue;
use dicom_core::{DataElement, Tag, VR};
use dicom_dictionary_std::tags;
use dicom_object::{FileMetaTableBuilder, InMemDicomObject};

use super::{dot, CT_IMAGE_STORAGE, EXPLICIT_VR_LE};
use crate::{ImagingError, Volume};

/// What identifies a written series.
#[derive(Debug, Clone)]
pub struct SeriesInfo {
    pub patient_name: String,
    pub patient_id: String,
    pub study_uid: String,
    pub series_uid: String,
    pub series_description: String,
}

impl SeriesInfo {
    /// Deterministic UIDs under the `2.25` root derived from `seed`.
    pub fn synthetic(seed: u64, description: &str) -> SeriesInfo {
        let h = |salt: u64| {
            let mut x = seed ^ salt.wrapping_mul(0x9E37_79B9_7F4A_7C15);
            x ^= x >> 33;
            x = x.wrapping_mul(0xff51_afd7_ed55_8ccd);
            x ^= x >> 33;
            x
        };
        SeriesInfo {
            patient_name: "Phantom^Head".into(),
            patient_id: format!("PHANTOM{:04}", seed % 10000),
            study_uid: format!("2.25.{}{}", h(1), h(2) % 1000),
            series_uid: format!("2.25.{}{}", h(3), h(4) % 1000),
            series_description: description.into(),
        }
    }
}

/// Writes `vol` as a DICOM CT Image Storage series in `dir`, one file per slice
/// (`slice_0001.dcm`, ...; explicit VR little endian), 16-bit unsigned pixels with
/// RescaleIntercept -1024 and RescaleSlope 1 (HU below -1024 are clamped).
///
/// The grid's first two axes must be orthogonal (they become the row and column
/// directions); the third gives ImagePositionPatient of each slice.
///
/// # Errors
/// [`ImagingError::InvalidParameter`] when the in-plane axes are not orthogonal,
/// [`ImagingError::Io`] or [`ImagingError::Dicom`] when a file cannot be written.
pub fn write_series(dir: &Path, vol: &Volume, info: &SeriesInfo) -> Result<(), ImagingError> {
    let [nx, ny, nz] = vol.dims;
    let sp = vol.affine.spacing();
    let u = vol.affine.column(0).map(|x| x / sp[0]);
    let v = vol.affine.column(1).map(|x| x / sp[1]);
    if dot(u, v).abs() > 1e-6 {
        return Err(ImagingError::InvalidParameter {
            what: "DICOM geometry".into(),
            reason: "the first two grid axes are not orthogonal".into(),
        });
    }
    std::fs::create_dir_all(dir).map_err(|e| ImagingError::io(dir, e))?;
    let ds = |x: f64| format!("{}", (x * 1e6).round() / 1e6);
    let multi = |xs: &[f64]| xs.iter().map(|&x| ds(x)).collect::<Vec<_>>().join("\\");
    for k in 0..nz {
        let pos = vol.position(0, 0, k);
        let mut pixels = Vec::with_capacity(nx * ny);
        for j in 0..ny {
            for i in 0..nx {
                let hu = vol.get(i, j, k) as f64;
                pixels.push((hu + 1024.0).round().clamp(0.0, 65535.0) as u16);
            }
        }
        let sop_uid = format!("{}.{}", info.series_uid, k + 1);
        let el = |tag: Tag, vr: VR, s: String| DataElement::new(tag, vr, PrimitiveValue::from(s));
        let obj = InMemDicomObject::from_element_iter([
            el(tags::SOP_CLASS_UID, VR::UI, CT_IMAGE_STORAGE.into()),
            el(tags::SOP_INSTANCE_UID, VR::UI, sop_uid.clone()),
            el(tags::MODALITY, VR::CS, "CT".into()),
            el(tags::PATIENT_NAME, VR::PN, info.patient_name.clone()),
            el(tags::PATIENT_ID, VR::LO, info.patient_id.clone()),
            el(tags::STUDY_INSTANCE_UID, VR::UI, info.study_uid.clone()),
            el(tags::SERIES_INSTANCE_UID, VR::UI, info.series_uid.clone()),
            el(
                tags::SERIES_DESCRIPTION,
                VR::LO,
                info.series_description.clone(),
            ),
            el(tags::SERIES_NUMBER, VR::IS, "1".into()),
            el(tags::INSTANCE_NUMBER, VR::IS, format!("{}", k + 1)),
            el(tags::IMAGE_POSITION_PATIENT, VR::DS, multi(&pos)),
            el(
                tags::IMAGE_ORIENTATION_PATIENT,
                VR::DS,
                multi(&[u[0], u[1], u[2], v[0], v[1], v[2]]),
            ),
            el(tags::PIXEL_SPACING, VR::DS, multi(&[sp[1], sp[0]])),
            el(tags::SLICE_THICKNESS, VR::DS, ds(sp[2])),
            el(tags::RESCALE_INTERCEPT, VR::DS, "-1024".into()),
            el(tags::RESCALE_SLOPE, VR::DS, "1".into()),
            el(tags::RESCALE_TYPE, VR::LO, "HU".into()),
            el(
                tags::PHOTOMETRIC_INTERPRETATION,
                VR::CS,
                "MONOCHROME2".into(),
            ),
            DataElement::new(tags::SAMPLES_PER_PIXEL, VR::US, PrimitiveValue::from(1u16)),
            DataElement::new(tags::ROWS, VR::US, PrimitiveValue::from(ny as u16)),
            DataElement::new(tags::COLUMNS, VR::US, PrimitiveValue::from(nx as u16)),
            DataElement::new(tags::BITS_ALLOCATED, VR::US, PrimitiveValue::from(16u16)),
            DataElement::new(tags::BITS_STORED, VR::US, PrimitiveValue::from(16u16)),
            DataElement::new(tags::HIGH_BIT, VR::US, PrimitiveValue::from(15u16)),
            DataElement::new(
                tags::PIXEL_REPRESENTATION,
                VR::US,
                PrimitiveValue::from(0u16),
            ),
            DataElement::new(tags::PIXEL_DATA, VR::OW, PrimitiveValue::U16(pixels.into())),
        ]);
        let file = obj
            .with_meta(
                FileMetaTableBuilder::new()
                    .transfer_syntax(EXPLICIT_VR_LE)
                    .media_storage_sop_class_uid(CT_IMAGE_STORAGE)
                    .media_storage_sop_instance_uid(sop_uid),
            )
            .map_err(|e| ImagingError::Dicom {
                path: dir.to_path_buf(),
                reason: format!("cannot build file meta: {e}"),
            })?;
        let path = dir.join(format!("slice_{:04}.dcm", k + 1));
        file.write_to_file(&path).map_err(|e| ImagingError::Dicom {
            path: path.clone(),
            reason: format!("cannot write: {e}"),
        })?;
    }
    Ok(())
}
