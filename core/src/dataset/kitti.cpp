// KITTI odometry benchmark sequences (Geiger, Lenz, Urtasun, CVPR 2012): a folder
// sequences/NN with image_0/, calib.txt and times.txt; the ground truth in ../../poses/NN.txt.
#include <cmath>
#include <cstdio>
#include <filesystem>

#include <Eigen/LU>
#include <opencv2/imgcodecs.hpp>

#include "dataset/kitti_calib.h"
#include "dataset/readers_common.h"
#include "dataset/text_table.h"
#include "monoscope/dataset.h"
#include "monoscope/error.h"

namespace monoscope {

namespace {

std::string frameImageName(std::size_t k) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%06zu.png", k);
  return buf;
}

}  // namespace

std::unique_ptr<Dataset> readKittiOdometry(const std::string& dirIn, const DatasetOptions& o) {
  namespace fs = std::filesystem;
  std::string why;
  if (!o.IsValid(&why)) throw Error(why);
  fs::path dir = fs::path(dirIn).lexically_normal();
  if (dir.filename().empty()) dir = dir.parent_path();
  if (!fs::is_directory(dir))
    throw Error(dirIn + ": not a folder (a KITTI odometry sequence is a folder sequences/NN)");
  const std::string seq = dir.filename().string();
  auto ds = std::make_unique<MemoryDataset>();
  auto& warn = ds->warning_list;

  // Frames: times.txt, one time per line; frame k's image is image_0/%06d.png.
  const std::string tpath = (dir / "times.txt").string();
  const fs::path imgDir = dir / "image_0";
  if (!fs::is_directory(imgDir))
    throw Error(imgDir.string() + ": missing (a KITTI odometry sequence has its left grey "
                                  "images in image_0/)");
  detail::TextTableOptions to;
  to.min_fields = to.max_fields = 1;
  to.strict = o.data_strict;
  detail::TimeColumn timeColumn(tpath, true);
  for (const auto& r : detail::readTextTable(tpath, to, &warn)) {
    Frame f;
    f.t = timeColumn.read(r);
    const std::string name = frameImageName(ds->frames.size());
    f.image_path = (imgDir / name).string();
    if (!detail::fileExists(f.image_path))
      throw Error(fileLineMessage(tpath, r.line,
                                  "frame " + std::to_string(ds->frames.size()) + "'s image " +
                                      f.image_path + " not found"));
    ds->frames.push_back(std::move(f));
  }
  if (ds->frames.empty()) throw Error(tpath + ": no frames (the file lists no time)");
  {
    std::size_t pngs = 0;
    for (const auto& e : fs::directory_iterator(imgDir))
      if (e.path().extension() == ".png") ++pngs;
    if (pngs > ds->frames.size())
      warn.push_back(imgDir.string() + ": " + std::to_string(pngs) + " images, times.txt lists " +
                     std::to_string(ds->frames.size()) + " frames: the images beyond are ignored");
  }

  // Camera: P0 of calib.txt; the size from the first image.
  const std::string cpath = (dir / "calib.txt").string();
  const detail::KittiCalibFile calib = detail::KittiCalibFile::read(cpath);
  if (!calib.has("P0"))
    throw Error(cpath + ": no 'P0:' line (the left grey camera's 3x4 projection matrix)");
  const cv::Mat first = cv::imread(ds->frames[0].image_path, cv::IMREAD_UNCHANGED);
  if (first.empty()) throw Error(ds->frames[0].image_path + ": cannot read image");
  ds->camera_ = calib.cameraFromProjection("P0", first.cols, first.rows);
  for (const char* key : {"P1", "P2", "P3", "Tr"})
    if (calib.has(key)) calib.numbers(key, 12);  // well-formed, though unused
  CameraMount m;
  m.height_m = o.data_camera_height_m;
  m.pitch_rad = o.data_camera_pitch_rad;
  ds->mount_ = m;

  // Ground truth: ../../poses/NN.txt, one 3x4 [R|t] per frame.
  const fs::path ppath = (dir.parent_path().parent_path() / "poses" / (seq + ".txt"));
  const std::string gpath = ppath.lexically_normal().string();
  const bool haveTruth = detail::fileExists(gpath);
  if (haveTruth) {
    detail::TextTableOptions po;
    po.min_fields = po.max_fields = 12;
    po.strict = o.data_strict;
    const auto rows = detail::readTextTable(gpath, po, &warn);
    if (rows.size() != ds->frames.size())
      throw Error(gpath + ": " + std::to_string(rows.size()) + " poses, but the sequence has " +
                  std::to_string(ds->frames.size()) + " frames (" + tpath +
                  "): one pose per frame expected");
    static const char* names[12] = {"r00", "r01", "r02", "tx", "r10", "r11",
                                    "r12", "ty",  "r20", "r21", "r22", "tz"};
    for (std::size_t k = 0; k < rows.size(); ++k) {
      double v[12];
      for (int i = 0; i < 12; ++i) v[i] = detail::fieldNumber(gpath, rows[k], i, names[i]);
      Eigen::Matrix3d R;
      R << v[0], v[1], v[2], v[4], v[5], v[6], v[8], v[9], v[10];
      if ((R.transpose() * R - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff() > 1e-2 ||
          R.determinant() < 0)
        throw Error(fileLineMessage(gpath, rows[k].line, "r00..r22 is not a rotation matrix"));
      // The optical axis R·(0,0,1) = (r02, r12, r22) on the road plane (x, z): beta = 0 along
      // +z of frame 0, counter-clockwise seen from above.
      if (std::hypot(v[2], v[10]) < 1e-6)
        throw Error(fileLineMessage(gpath, rows[k].line,
                                    "the optical axis is vertical: no heading on the road"));
      const Pose2 g(v[3], v[11], wrapTwoPi(std::atan2(-v[2], v[10])));
      ds->frames[k].ground_truth = g;
      Eigen::Matrix<double, 3, 4> T;
      T << v[0], v[1], v[2], v[3], v[4], v[5], v[6], v[7], v[8], v[9], v[10], v[11];
      ds->frames[k].camera_pose_3d = T;
      ds->ground_truth_track.push_back({ds->frames[k].t, g});
    }
  }

  ds->info_.format = "kitti";
  ds->info_.source = dir.string();
  ds->info_.name = "KITTI odometry " + seq;
  detail::odometryFromTruth(*ds, o, dir.string(), "a KITTI odometry sequence",
                            haveTruth ? gpath : gpath + ", which is absent");
  ds->finalize();
  return ds;
}

}  // namespace monoscope
