// The collection commands' journal, --resume and MPI runs (docs/scaling.md): a run
// killed with SIGKILL midway and resumed writes the files of an uninterrupted run byte
// for byte; so does one whose journal's last record is torn or corrupt; a journal of
// other inputs or settings is refused; SIGTERM stops cleanly with exit code 4; and
// `mpirun -np 1, 2, 3` writes the files of one process. summary.json is compared
// without what differs between runs by design: its timings (keys "seconds*"),
// peak_memory_mb and workers.
#include <fcntl.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <map>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "cli_test_util.h"
#include "test_util.h"

namespace shellspace {
namespace {

namespace fs = std::filesystem;
using testing::RunTool;
using testing::ToolRun;

std::string Collection(const std::string& name) { return testing::DataPath("collection/" + name); }

// The first `count` plates of data/collection.
std::string Shapes(int count) {
  const std::vector<std::string> names = {"flat.obj",   "bent_x.obj",      "twisted.obj",     "bent_y.obj",
                                          "bent_xy.obj", "bent_x_more.obj", "twisted_more.obj", "bent_twisted.obj",
                                          "bent_x_down.obj", "twisted_back.obj"};
  std::string shapes;
  for (int i = 0; i < count; ++i) shapes += Collection(names[i]) + " ";
  return shapes;
}

// Eight plates, K = 2, one pair at a time: 28 pairs of about a tenth of a second, long
// enough to be killed midway.
std::string DistancesArgs(const std::string& out) {
  return "distances " + Shapes(8) + "--steps 2 --threads 1 --workers 1 --out " + out;
}

// PGA's logarithms at a given base point (no mean to compute first), one at a time.
std::string PgaArgs(const std::string& out, int shapes = 6) {
  return "pga " + Shapes(shapes) + "--base " + Collection("flat.obj") + " --steps 2 --threads 1 --modes 1 --out " +
         out;
}

// The summary without what differs between runs: timings, memory, workers.
nlohmann::json Comparable(nlohmann::json value) {
  if (value.is_object()) {
    nlohmann::json kept = nlohmann::json::object();
    for (auto& [key, item] : value.items()) {
      if (key.rfind("seconds", 0) == 0 || key == "peak_memory_mb" || key == "workers") continue;
      kept[key] = Comparable(item);
    }
    return kept;
  }
  if (value.is_array())
    for (nlohmann::json& item : value) item = Comparable(item);
  return value;
}

// Every file under `dir` by relative path: the contents, summary.json made Comparable
// and with `dir` in its file names replaced; the journal left out.
std::map<std::string, std::string> Outputs(const std::string& dir) {
  std::map<std::string, std::string> files;
  for (const fs::directory_entry& entry : fs::recursive_directory_iterator(dir)) {
    if (!entry.is_regular_file() || entry.path().extension() == ".journal") continue;
    const std::string name = fs::relative(entry.path(), dir).string();
    std::string text = testing::ReadFile(entry.path().string());
    if (name == "summary.json") {
      // The files it lists are under `dir`.
      for (size_t at; (at = text.find(dir)) != std::string::npos;) text.replace(at, dir.size(), "OUT");
      text = Comparable(nlohmann::json::parse(text)).dump(1);
    }
    files[name] = text;
  }
  return files;
}

void ExpectSameOutputs(const std::string& expected, const std::string& actual) {
  const std::map<std::string, std::string> a = Outputs(expected), b = Outputs(actual);
  ASSERT_GT(a.size(), 1u);
  ASSERT_EQ(a.size(), b.size()) << expected << " vs " << actual;
  for (const auto& [name, text] : a) {
    ASSERT_TRUE(b.count(name)) << name;
    EXPECT_TRUE(b.at(name) == text) << name << " differs between " << expected << " and " << actual;
  }
}

// Starts the tool with `args` (stdout discarded, stderr into `err`) in the background.
pid_t StartTool(const std::string& args, const std::string& err) {
  const pid_t pid = fork();
  if (pid == 0) {
    execl("/bin/sh", "sh", "-c", ("exec " + std::string(SHELLSPACE_TOOL) + " " + args + " >/dev/null 2>" + err).c_str(),
          static_cast<char*>(nullptr));
    _exit(127);
  }
  return pid;
}

// Waits (at most a minute) until `err` shows `marker` (a progress line: the journal has
// that item by then); false where the process finished first.
bool WaitUntilPrinted(pid_t pid, const std::string& err, const std::string& marker) {
  for (int waited = 0; waited < 1200; ++waited) {
    if (testing::ReadFile(err).find(marker) != std::string::npos) return true;
    int status = 0;
    if (waitpid(pid, &status, WNOHANG) == pid) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  return false;
}

// Runs the tool with `args` until `err` shows `marker`, then SIGKILLs it. Returns
// whether it was still running, i.e. killed before the end.
bool KillWhenPrinted(const std::string& args, const std::string& err, const std::string& marker) {
  const pid_t pid = StartTool(args, err);
  const bool running = WaitUntilPrinted(pid, err, marker);
  kill(pid, SIGKILL);
  int status = 0;
  waitpid(pid, &status, 0);
  return running && WIFSIGNALED(status) && WTERMSIG(status) == SIGKILL;
}

// The uninterrupted run's folder, computed once per argument builder.
std::string Reference(const std::string& name, const std::function<std::string(const std::string&)>& args) {
  static std::map<std::string, std::string> done;
  if (!done.count(name)) {
    const std::string out = testing::TempDir() + "/" + name;
    const ToolRun run = RunTool(args(out) + " --quiet");
    EXPECT_EQ(run.exit_code, 0) << run.err;
    done[name] = out;
  }
  return done[name];
}

std::string DistancesReference() { return Reference("distances", [](const std::string& o) { return DistancesArgs(o); }); }
std::string PgaReference() { return Reference("pga", [](const std::string& o) { return PgaArgs(o); }); }

TEST(CliResume, KilledDistancesResumeToTheUninterruptedRunsFiles) {
  const std::string out = testing::TempDir() + "/out";
  ASSERT_TRUE(KillWhenPrinted(DistancesArgs(out), out + ".err", "pair 4/28"));
  ASSERT_TRUE(fs::exists(out + "/distances.journal"));
  EXPECT_FALSE(fs::exists(out + "/distances.csv"));
  const ToolRun resumed = RunTool(DistancesArgs(out) + " --resume");
  ASSERT_EQ(resumed.exit_code, 0) << resumed.err;
  // The four journaled pairs (or more) are not computed again.
  EXPECT_NE(resumed.err.find("items already done"), std::string::npos) << resumed.err;
  EXPECT_EQ(resumed.err.find("/28:"), std::string::npos) << resumed.err;  // fewer pairs to compute
  ExpectSameOutputs(DistancesReference(), out);
  // Only an unfinished run keeps its journal.
  EXPECT_FALSE(fs::exists(out + "/distances.journal"));
}

TEST(CliResume, KilledPgaResumesToTheUninterruptedRunsFiles) {
  const std::string out = testing::TempDir() + "/out";
  ASSERT_TRUE(KillWhenPrinted(PgaArgs(out), out + ".err", "logarithm 2/6"));
  const ToolRun resumed = RunTool(PgaArgs(out) + " --resume");
  ASSERT_EQ(resumed.exit_code, 0) << resumed.err;
  EXPECT_NE(resumed.err.find("items already done"), std::string::npos) << resumed.err;
  ExpectSameOutputs(PgaReference(), out);
}

// A journal cut off in its last record (as a crash mid-write leaves it) or with that
// record's bytes flipped: the record is dropped and its item computed again.
TEST(CliResume, ATornOrCorruptLastRecordIsDroppedAndRecomputed) {
  const std::string out = testing::TempDir() + "/out";
  ASSERT_TRUE(KillWhenPrinted(DistancesArgs(out), out + ".err", "pair 5/28"));
  const std::string journal = out + "/distances.journal";
  const std::string whole = testing::ReadFile(journal);
  for (const char* damage : {"torn", "flipped"}) {
    SCOPED_TRACE(damage);
    std::string text = whole;
    if (std::string(damage) == "torn") {
      text.resize(text.size() - 30);  // within the last record (each is over 100 bytes)
    } else {
      for (size_t i = text.size() - 60; i < text.size() - 50; ++i) text[i] = static_cast<char>(text[i] ^ 0x5a);
    }
    std::ofstream(journal, std::ios::binary | std::ios::trunc) << text;
    const ToolRun resumed = RunTool(DistancesArgs(out) + " --resume");
    ASSERT_EQ(resumed.exit_code, 0) << resumed.err;
    EXPECT_NE(resumed.err.find("dropped its damaged end"), std::string::npos) << resumed.err;
    ExpectSameOutputs(DistancesReference(), out);
  }
}

TEST(CliResume, AJournalOfOtherInputsOrSettingsIsRefused) {
  const std::string out = testing::TempDir() + "/out";
  ASSERT_TRUE(KillWhenPrinted(DistancesArgs(out), out + ".err", "pair 2/28"));
  const std::string before = testing::ReadFile(out + "/distances.journal");
  const std::string same = "--steps 2 --threads 1 --workers 1";
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"distances " + Shapes(7) + same, "its input shapes differ"},
      {"distances " + Shapes(8) + "--steps 3 --threads 1 --workers 1", "its settings differ"},
      {"distances " + Shapes(8) + same + " --tolerance 1e-9", "its settings differ"},
      {"distances " + Shapes(8) + "--steps 2 --threads 2 --workers 1", "its settings differ"},  // a pair's bits
  };
  for (const auto& [args, reason] : cases) {
    SCOPED_TRACE(args);
    const ToolRun run = RunTool(args + " --out " + out + " --resume --quiet");
    EXPECT_EQ(run.exit_code, 1) << run.err;
    EXPECT_EQ(run.err, "shellspace: error: " + out + "/distances.journal: not the journal of this run (" + reason +
                           "); remove it, or run without --resume to start over\n");
  }
  EXPECT_EQ(testing::ReadFile(out + "/distances.journal"), before);  // refused, not touched
  // Another task's journal has another name: not in the way.
  EXPECT_EQ(RunTool(PgaArgs(out, 3) + " --resume --quiet").exit_code, 0);
  // More workers change no result: the journal is this run's.
  const ToolRun more_workers = RunTool("distances " + Shapes(8) + "--steps 2 --threads 1 --workers 2 --out " + out +
                                       " --resume --quiet");
  EXPECT_EQ(more_workers.exit_code, 0) << more_workers.err;
  const ToolRun no_out = RunTool("distances " + Shapes(3) + "--steps 2 --resume");
  EXPECT_EQ(no_out.exit_code, 1);
  EXPECT_EQ(no_out.err, "shellspace: error: --resume needs --out DIR (the journal is DIR/distances.journal)\n");
}

TEST(CliResume, SigtermStopsCleanlyWithExitCode4AndTheJournalIntact) {
  const std::string out = testing::TempDir() + "/out";
  const std::string err = out + ".err";
  const pid_t pid = StartTool(DistancesArgs(out), err);
  ASSERT_TRUE(WaitUntilPrinted(pid, err, "pair 2/28"));
  kill(pid, SIGTERM);
  int status = 0;
  waitpid(pid, &status, 0);
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 4);
  const std::string text = testing::ReadFile(err);
  EXPECT_NE(text.find("shellspace: stopped ("), std::string::npos) << text;
  EXPECT_NE(text.find(out + "/distances.journal (rerun with --resume to continue)"), std::string::npos) << text;
  EXPECT_FALSE(fs::exists(out + "/distances.csv"));
  const ToolRun resumed = RunTool(DistancesArgs(out) + " --resume");
  ASSERT_EQ(resumed.exit_code, 0) << resumed.err;
  EXPECT_EQ(resumed.err.find("dropped"), std::string::npos) << resumed.err;  // nothing torn
  ExpectSameOutputs(DistancesReference(), out);
}

// Pairs that do not converge (one Newton iteration allowed) are recorded with their
// residual, the others go on, the summary lists them and the exit code is 3.
TEST(CliResume, UnconvergedPairsAreRecordedListedAndExit3) {
  const std::string out = testing::TempDir() + "/out";
  const std::string args = "distances " + Shapes(3) + "--steps 2 --threads 1 --max-iterations 1 --keep-unconverged --out " + out;
  const ToolRun run = RunTool(args);
  EXPECT_EQ(run.exit_code, 3) << run.err;
  EXPECT_NE(run.err.find("not converged so far"), std::string::npos) << run.err;
  EXPECT_NE(run.err.find("pairs did not converge; first: 0 -> 1 (EL residual "), std::string::npos) << run.err;
  const nlohmann::json summary = nlohmann::json::parse(testing::ReadFile(out + "/summary.json"));
  EXPECT_EQ(summary["converged"], false);
  ASSERT_EQ(summary["pairs"].size(), 3u);
  size_t unconverged = 0;
  for (const nlohmann::json& pair : summary["pairs"]) unconverged += pair["converged"] ? 0 : 1;
  ASSERT_GT(unconverged, 0u);
  ASSERT_EQ(summary["unconverged"].size(), unconverged);
  EXPECT_GT(summary["unconverged"][0]["el_residual"].get<double>(), 0.0);
  EXPECT_FALSE(fs::exists(out + "/distances.journal"));  // the run finished
}

// `mpirun -np N` with what this machine needs: more ranks than cores, and root.
std::string Mpirun(int ranks) {
  std::string command = std::string(SHELLSPACE_MPIEXEC) + " --oversubscribe -np " + std::to_string(ranks);
  if (geteuid() == 0) command += " --allow-run-as-root";
  return command + " " + SHELLSPACE_TOOL + " ";
}

ToolRun RunUnderMpi(int ranks, const std::string& args) { return testing::RunProgram(Mpirun(ranks), args); }

#define SKIP_WITHOUT_MPI()                                                               \
  if (std::string(SHELLSPACE_MPIEXEC).empty()) GTEST_SKIP() << "built without MPI"

TEST(CliMpi, DistancesAndPgaOnOneTwoAndThreeRanksWriteTheFilesOfOneProcess) {
  SKIP_WITHOUT_MPI();
  for (int ranks : {1, 2, 3}) {
    SCOPED_TRACE(ranks);
    const std::string dir = testing::TempDir();
      const ToolRun d = RunUnderMpi(ranks, DistancesArgs(dir + "/distances") + " --quiet");
    ASSERT_EQ(d.exit_code, 0) << d.err;
    ExpectSameOutputs(DistancesReference(), dir + "/distances");
    const ToolRun p = RunUnderMpi(ranks, PgaArgs(dir + "/pga") + " --quiet");
    ASSERT_EQ(p.exit_code, 0) << p.err;
    ExpectSameOutputs(PgaReference(), dir + "/pga");
  }
}

// `run` of a distances scene works under mpirun as the subcommand does.
TEST(CliMpi, ADistancesSceneRunsOnTwoRanksAsInOneProcess) {
  SKIP_WITHOUT_MPI();
  const std::string dir = testing::TempDir();
  nlohmann::json shapes = nlohmann::json::array();
  for (const char* name : {"flat.obj", "bent_x.obj", "twisted.obj", "bent_y.obj"}) shapes.push_back(Collection(name));
  const nlohmann::json scene = {{"task", "distances"}, {"shapes", shapes}, {"steps", 2}, {"solver", {{"threads", 1}}}};
  std::ofstream(dir + "/scene.json") << scene.dump();
  const ToolRun one = RunTool("run " + dir + "/scene.json --out " + dir + "/one --quiet");
  ASSERT_EQ(one.exit_code, 0) << one.err;
  const ToolRun two = RunUnderMpi(2, "run " + dir + "/scene.json --out " + dir + "/two --quiet");
  ASSERT_EQ(two.exit_code, 0) << two.err;
  ExpectSameOutputs(dir + "/one", dir + "/two");
}

// A journal is the same whatever the ranks: a serial run killed midway continues on
// three ranks, and the result is still one process's.
TEST(CliMpi, AKilledSerialRunResumesOnThreeRanks) {
  SKIP_WITHOUT_MPI();
  const std::string out = testing::TempDir() + "/out";
  ASSERT_TRUE(KillWhenPrinted(DistancesArgs(out), out + ".err", "pair 4/28"));
  const ToolRun resumed = RunUnderMpi(3, DistancesArgs(out) + " --resume");
  ASSERT_EQ(resumed.exit_code, 0) << resumed.err;
  EXPECT_NE(resumed.err.find("items already done"), std::string::npos) << resumed.err;
  ExpectSameOutputs(DistancesReference(), out);
}

TEST(CliMpi, AMismatchedJournalIsRefusedOnceWithExitCode1OnEveryRank) {
  SKIP_WITHOUT_MPI();
  const std::string out = testing::TempDir() + "/out";
  ASSERT_TRUE(KillWhenPrinted(DistancesArgs(out), out + ".err", "pair 2/28"));
  const ToolRun run = RunUnderMpi(2, "distances " + Shapes(8) + "--steps 3 --threads 1 --out " + out + " --resume");
  EXPECT_EQ(run.exit_code, 1);
  // Printed by rank 0 alone (mpirun adds its own lines after it).
  const std::string line = "shellspace: error: " + out +
                           "/distances.journal: not the journal of this run (its settings differ); remove it, or "
                           "run without --resume to start over\n";
  EXPECT_EQ(run.err.rfind(line, 0), 0u) << run.err;
  EXPECT_EQ(run.err.find("shellspace: error", 1), std::string::npos) << run.err;
}

}  // namespace
}  // namespace shellspace
