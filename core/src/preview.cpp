#include "monoscope/preview.h"

namespace monoscope {

ParamModule PreviewOptions::paramModule() {
  return {"preview", "Motion preview", MONOSCOPE_PARAM_DEFS(MONOSCOPE_PREVIEW_PARAMS, "preview"),
          {}};
}

PreviewOptions PreviewOptions::fromParams(const ParamSet& p_) {
  PreviewOptions o_;
  MONOSCOPE_READ_PARAMS(MONOSCOPE_PREVIEW_PARAMS)
  return o_;
}

MotionPreview sampleMotionPreview(const ParamSet& p) {
  const MotionOptions mo = MotionOptions::fromParams(p);
  const PreviewOptions po = PreviewOptions::fromParams(p);
  const auto model = makeMotionModel(mo);
  MotionPreview out;
  out.model = model->name();
  out.start = Pose2(0, 0, 0);
  const Pose2 odomEnd = out.start.compose(po.preview_side, po.preview_forward, po.preview_rot);
  out.expected = model->apply(out.start, out.start, odomEnd);
  out.samples.assign(static_cast<std::size_t>(po.preview_samples), out.start);
  Rng rng(p.seed());
  model->propagate(out.start, odomEnd, out.samples.data(), out.samples.size(), rng);
  return out;
}

}  // namespace monoscope
