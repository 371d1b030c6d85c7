//! The per-frame front end every real detector runs on: look-up-table segmentation with
//! static or automatically calibrated colour filters ([`crate::calibration`]), and the
//! frame's image quality ([`crate::quality`]).
//!
//! Per frame ([`Frontend::run`], or [`process`](Frontend::process) then
//! [`finish`](Frontend::finish)):
//! 1. (`calibration = "auto"`) the calibrator estimates the light from the carpet and
//!    recalibrates the filters whose quality dropped (the look-up table is rebuilt then,
//!    only on a recalibration); with `local_light` also per image cell, where cells lit
//!    differently from the frame get filters of their own
//!    ([`crate::calibration::LocalLight`]);
//! 2. the frame is classified through the look-up table of its colour space (with
//!    `local_light`, each cell through its own), cleaned, and measured ([`Segmenter`]);
//! 3. the image-quality features and class are computed with the committed tree;
//! 4. the detector scans the segmentation;
//! 5. (auto) the filter-quality rules judge the colour distributions given what the
//!    detector reported, and an exposure change may be requested (returned by `run` /
//!    `process`; the run loop sends it to the camera).
//!
//! Parameters: `calibration` (`static` | `auto`, default `static`), `cleanup_k` (default
//! 2, 0–8; see [`crate::segment`]) and the calibration keys of [`crate::calibration`]
//! (read in both modes, used in `auto`).
//!
//! After warm-up (the first frame of a size, the first quality vector) nothing allocates
//! per frame except a look-up-table rebuild after a recalibration.

use crate::calibration::{CalibrationParams, CalibrationTable, Calibrator};
use crate::colour::{ColourTable, ColourTables, Lut};
use crate::quality::{self, N_FEATURES, QualityModel};
use crate::segment::{CLEANUP_K, Segmenter};
use camera::{ColourSpace, Frame, SensorControls};
use field::params::Choice;
use field::{FrameQuality, ParamError, Params, Percepts, QualityClass};

/// Calibration modes (parameter `calibration`), the default first.
pub const CALIBRATION_MODES: &[&str] = &["static", "auto"];

/// The front end (module docs).
#[derive(Debug, Clone)]
pub struct Frontend {
    statics: ColourTables,
    static_luts: [Lut; 2],
    calibrator: Option<Calibrator>,
    auto_lut: Option<Lut>,
    seg: Segmenter,
    model: QualityModel,
    features: [f32; N_FEATURES],
    class: Option<QualityClass>,
    spare: Vec<f32>,
}

fn space_index(cs: ColourSpace) -> usize {
    match cs {
        ColourSpace::YCbCr => 0,
        ColourSpace::Yuv => 1,
    }
}

impl Frontend {
    /// The front end with the committed colour tables, calibration table and quality tree.
    pub fn new(params: &Params) -> Result<Frontend, ParamError> {
        Self::with_parts(
            params,
            &ColourTables::defaults(),
            CalibrationTable::committed(),
            QualityModel::committed(),
        )
    }

    /// The front end with explicit static tables, calibration table and quality model.
    pub fn with_parts(
        params: &Params,
        statics: &ColourTables,
        table: CalibrationTable,
        model: QualityModel,
    ) -> Result<Frontend, ParamError> {
        let mode = params.choice(Choice::new(
            "calibration",
            CALIBRATION_MODES,
            "colour filters: the static tables, or calibrated automatically from the carpet",
        ))?;
        let k = params.int(CLEANUP_K)? as u8;
        let cp = CalibrationParams::from_params(params)?;
        Ok(Frontend {
            statics: *statics,
            static_luts: [Lut::build(&statics.ycbcr), Lut::build(&statics.yuv)],
            calibrator: (mode == "auto").then(|| Calibrator::new(cp, table, statics)),
            auto_lut: None,
            seg: Segmenter::new(0, 0, k),
            model,
            features: [0.0; N_FEATURES],
            class: None,
            spare: Vec::with_capacity(N_FEATURES),
        })
    }

    /// Whether the filters are calibrated automatically.
    pub fn is_auto(&self) -> bool {
        self.calibrator.is_some()
    }

    /// The calibrator (auto mode).
    pub fn calibrator(&self) -> Option<&Calibrator> {
        self.calibrator.as_ref()
    }

    /// The filter boxes the last frame was segmented with.
    pub fn table(&self, cs: ColourSpace) -> &ColourTable {
        match &self.calibrator {
            Some(c) if self.auto_lut.is_some() => c.current(),
            _ => self.statics.for_space(cs),
        }
    }

    /// Steps 1–3 of the module docs for `frame`, captured with `sensor`; returns the
    /// exposure request (auto mode). Call [`finish`](Self::finish) after the detector.
    pub fn process(&mut self, frame: &Frame, sensor: &SensorControls) -> Option<SensorControls> {
        match self.calibrator.as_mut() {
            Some(c) => {
                if c.begin_frame(frame, sensor) || self.auto_lut.is_none() {
                    self.auto_lut = Some(Lut::build(c.current()));
                }
                let lut = self.auto_lut.as_ref().expect("built above");
                match c.local().filter(|l| l.any_local()) {
                    Some(l) => self
                        .seg
                        .segment_rows(frame, |y, px, ids| l.classify_row(lut, y, px, ids)),
                    None => self.seg.segment(frame, lut),
                }
            }
            None => self
                .seg
                .segment(frame, &self.static_luts[space_index(frame.colour_space)]),
        }
        quality::features(&self.seg, &mut self.features);
        self.class = Some(self.model.classify(&self.features));
        self.calibrator
            .as_mut()
            .and_then(|c| c.exposure_request(sensor))
    }

    /// Step 5 of the module docs, and the frame's quality into `out.quality` (reusing the
    /// feature vector [`run`](Self::run) reclaimed from the previous frame).
    pub fn finish(&mut self, out: &mut Percepts) {
        if let Some(c) = self.calibrator.as_mut() {
            c.observe(&self.seg, out);
        }
        if let Some(class) = self.class {
            let mut v = std::mem::take(&mut self.spare);
            v.clear();
            v.extend_from_slice(&self.features);
            out.quality = Some(FrameQuality { class, features: v });
        }
    }

    /// The whole frame: reclaims `out`'s previous quality vector, [`process`](Self::process),
    /// `detect(segmentation, out)` (which replaces `out`'s percepts), [`finish`](Self::finish).
    /// Returns the exposure request.
    pub fn run(
        &mut self,
        frame: &Frame,
        sensor: &SensorControls,
        out: &mut Percepts,
        detect: impl FnOnce(&Segmenter, &mut Percepts),
    ) -> Option<SensorControls> {
        if let Some(q) = out.quality.take()
            && q.features.capacity() >= N_FEATURES
        {
            self.spare = q.features;
        }
        let request = self.process(frame, sensor);
        detect(&self.seg, out);
        self.finish(out);
        request
    }

    /// The segmentation of the last frame.
    pub fn segmenter(&self) -> &Segmenter {
        &self.seg
    }

    /// The last frame's quality features ([`crate::quality`] order).
    pub fn features(&self) -> &[f32; N_FEATURES] {
        &self.features
    }

    /// The last frame's quality (class and features), once a frame was processed.
    pub fn quality(&self) -> Option<FrameQuality> {
        self.class.map(|class| FrameQuality {
            class,
            features: self.features.to_vec(),
        })
    }

    /// The quality model in use.
    pub fn model(&self) -> &QualityModel {
        &self.model
    }
}
