#include "test_util.h"

#include <sys/wait.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>

#include <Eigen/Geometry>
#include <Eigen/SVD>

namespace shellspace {
namespace testing {

std::string DataPath(const std::string& name) { return std::string(SHELLSPACE_DATA_DIR) + "/" + name; }

std::string SharedDataPath(const std::string& name) {
  const std::string path = std::string(SHELLSPACE_SHARED_DATA_DIR) + "/" + name;
  return std::filesystem::exists(path) ? path : std::string();
}

Positions Perturb(const Positions& positions, double amplitude, std::mt19937* rng) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  Positions out = positions;
  for (Eigen::Index i = 0; i < out.size(); ++i) out.data()[i] += amplitude * u(*rng);
  return out;
}

Positions RandomRigidMotion(const Positions& positions, std::mt19937* rng) {
  std::normal_distribution<double> n(0.0, 1.0);
  Eigen::Quaterniond q(n(*rng), n(*rng), n(*rng), n(*rng));
  q.normalize();
  const Eigen::Matrix3d R = q.toRotationMatrix();
  const Eigen::RowVector3d t(n(*rng), n(*rng), n(*rng));
  Positions out(positions.rows(), 3);
  for (Eigen::Index i = 0; i < positions.rows(); ++i) out.row(i) = positions.row(i) * R.transpose() + t;
  return out;
}

double AlignedDistance(const Positions& a, const Positions& b) {
  const Eigen::RowVector3d ca = a.colwise().mean(), cb = b.colwise().mean();
  const Eigen::MatrixXd a0 = a.rowwise() - ca, b0 = b.rowwise() - cb;
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(b0.transpose() * a0, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d d = Eigen::Matrix3d::Identity();
  d(2, 2) = (svd.matrixV() * svd.matrixU().transpose()).determinant() < 0 ? -1.0 : 1.0;
  const Eigen::Matrix3d rotation = svd.matrixV() * d * svd.matrixU().transpose();  // a ~ R b
  return (b0 * rotation.transpose() - a0).rowwise().norm().maxCoeff();
}

std::string TempDir() {
  std::string pattern = (std::filesystem::temp_directory_path() / "shellspace_test_XXXXXX").string();
  if (!mkdtemp(pattern.data())) std::abort();
  return pattern;
}

std::string ErrorOf(const std::function<void()>& run) {
  try {
    run();
  } catch (const Error& e) {
    return e.what();
  }
  return "(no error)";
}

std::string ReadFile(const std::string& path) {
  std::ifstream in(path);
  return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

ToolRun RunProgram(const std::string& program, const std::string& args) {
  const std::string dir = TempDir();
  const std::string command = program + " " + args + " > " + dir + "/out 2> " + dir + "/err";
  const int status = std::system(command.c_str());
  return {WEXITSTATUS(status), ReadFile(dir + "/out"), ReadFile(dir + "/err")};
}

}  // namespace testing
}  // namespace shellspace
