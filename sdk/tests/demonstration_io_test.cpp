#include <gtest/gtest.h>
#include <unistd.h>

#include <atomic>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <random>
#include <sstream>
#include <string>

#include "rhr/sdk/demonstration_io.hpp"
#include "rhr_test/temp_dir.hpp"

namespace fs = std::filesystem;
using rhr::sdk::Demonstration;
using rhr::sdk::DemonstrationFileError;
using rhr::sdk::DemonstrationSet;
using rhr::sdk::read_demonstrations;
using rhr::sdk::resample;
using rhr::sdk::write_demonstrations;

namespace {

// Each test's files live in their own temporary directory.
class TempDir : public rhr_test::TempDir {
 public:
  TempDir() : rhr_test::TempDir("rhr_demonstration_io_test") {}
};

std::uint64_t bits(double v) {
  std::uint64_t b = 0;
  std::memcpy(&b, &v, sizeof b);
  return b;
}

void expect_same_bits(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b, const char* what) {
  ASSERT_EQ(a.rows(), b.rows()) << what;
  ASSERT_EQ(a.cols(), b.cols()) << what;
  for (Eigen::Index i = 0; i < a.size(); ++i) {
    EXPECT_EQ(bits(a(i)), bits(b(i))) << what << " element " << i << ": " << a(i) << " vs " << b(i);
  }
}

// The message of the DemonstrationFileError that reading `file` raises.
std::string error_of(const fs::path& file, const std::vector<std::string>& states = {"x", "y"},
                     const std::vector<std::string>& velocities = {}) {
  try {
    read_demonstrations(file, states, velocities);
  } catch (const DemonstrationFileError& e) {
    return e.what();
  } catch (const std::exception& e) {
    return std::string("unexpected exception: ") + e.what();
  }
  return "no error";
}

// Two demos of (x, y) with velocities; awkward numbers to test exactness.
DemonstrationSet make_set() {
  DemonstrationSet set;
  set.state_names = {"x", "y"};
  set.frame = "target";
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int id : {4, 11}) {
    Demonstration d;
    d.id = id;
    d.time_s = Eigen::VectorXd::LinSpaced(25, 0.0, 1.0 / 3.0);
    d.position.resize(2, 25);
    d.velocity.resize(2, 25);
    for (Eigen::Index i = 0; i < d.position.size(); ++i) {
      d.position(i) = u(rng) * 1e-7;
      d.velocity(i) = u(rng) * 1e12;
    }
    d.position(0, 0) = -0.0;
    set.demos.push_back(d);
  }
  return set;
}

std::string first_line(const fs::path& file) {
  std::ifstream in(file);
  std::string line;
  std::getline(in, line);
  return line;
}

}  // namespace

TEST(DemonstrationFile, ReadsTheLasaLayout) {
  TempDir dir;
  const fs::path file = dir.write("lasa.csv",
                                  "demo,t,x,y,vx,vy\n"
                                  "1,0,-30.5,12,1.5,-2\n"
                                  "1,0.01,-30.4,11.9,1.25,-1.75\n"
                                  "1,0.02,-30.3,11.85,1,-1.5\n"
                                  "2,0,25,-4,0,0.5\n"
                                  "2,0.5,24,-3,-2,2\n");
  const DemonstrationSet set = read_demonstrations(file, {"x", "y"}, {"vx", "vy"});
  EXPECT_EQ(set.state_names, (std::vector<std::string>{"x", "y"}));
  EXPECT_EQ(set.frame, "");
  ASSERT_EQ(set.demos.size(), 2u);
  const Demonstration& a = set.demos[0];
  EXPECT_EQ(a.id, 1);
  ASSERT_EQ(a.time_s.size(), 3);
  EXPECT_EQ(a.time_s[1], 0.01);
  ASSERT_EQ(a.position.rows(), 2);
  ASSERT_EQ(a.position.cols(), 3);
  EXPECT_EQ(a.position(0, 2), -30.3);
  EXPECT_EQ(a.position(1, 1), 11.9);
  ASSERT_EQ(a.velocity.rows(), 2);
  ASSERT_EQ(a.velocity.cols(), 3);
  EXPECT_EQ(a.velocity(0, 1), 1.25);
  EXPECT_EQ(a.velocity(1, 2), -1.5);
  const Demonstration& b = set.demos[1];
  EXPECT_EQ(b.id, 2);
  EXPECT_EQ(b.time_s[1], 0.5);
  EXPECT_EQ(b.position(1, 0), -4.0);
  EXPECT_EQ(b.velocity(0, 1), -2.0);

  // The same file without naming velocity columns: no velocities.
  const DemonstrationSet positions = read_demonstrations(file, {"y"});
  EXPECT_EQ(positions.demos[0].position.rows(), 1);
  EXPECT_EQ(positions.demos[0].position(0, 0), 12.0);
  EXPECT_EQ(positions.demos[0].velocity.size(), 0);
}

TEST(DemonstrationFile, ColumnsInAnyOrderAndDemosByFirstAppearance) {
  TempDir dir;
  const fs::path file = dir.write("mixed.csv",
                                  " note , y ,t,demo, x\n"
                                  "free text,1,0,7,10\n"
                                  "more,2,0,3,20\n"
                                  ",3, 1 ,7,11\n"
                                  "x,4,2,3,21\n"
                                  "\n"
                                  "y,5,+2.5e0,7,12\n");
  const DemonstrationSet set = read_demonstrations(file, {"x", "y"});
  ASSERT_EQ(set.demos.size(), 2u);
  EXPECT_EQ(set.demos[0].id, 7);
  EXPECT_EQ(set.demos[1].id, 3);
  ASSERT_EQ(set.demos[0].time_s.size(), 3);
  EXPECT_EQ(set.demos[0].time_s[2], 2.5);
  EXPECT_EQ(set.demos[0].position(0, 1), 11.0);
  EXPECT_EQ(set.demos[0].position(1, 2), 5.0);
  EXPECT_EQ(set.demos[1].position(0, 1), 21.0);
  EXPECT_EQ(set.demos[1].time_s[1], 2.0);
}

TEST(DemonstrationFile, CrlfAndByteOrderMarkAreTolerated) {
  TempDir dir;
  const fs::path file = dir.write("excel.csv",
                                  "\xEF\xBB\xBF"
                                  "demo,t,x,y\r\n1,0,1,2\r\n1,1,3,4\r\n");
  const DemonstrationSet set = read_demonstrations(file, {"x", "y"});
  ASSERT_EQ(set.demos.size(), 1u);
  EXPECT_EQ(set.demos[0].position(1, 1), 4.0);
  EXPECT_EQ(set.demos[0].time_s[1], 1.0);
}

TEST(DemonstrationFile, MissingColumnsListTheHeader) {
  TempDir dir;
  const fs::path file = dir.write("a.csv", "demo,t,x,y\n1,0,1,2\n1,1,3,4\n");
  const std::string f = file.string();
  EXPECT_EQ(error_of(file, {"x", "z"}), f + ":1: no column 'z'; the header has: demo, t, x, y");
  EXPECT_EQ(error_of(file, {"x", "y"}, {"vx", "vy"}),
            f + ":1: no column 'vx'; the header has: demo, t, x, y");
  const fs::path no_time = dir.write("b.csv", "demo,time,x,y\n1,0,1,2\n");
  EXPECT_EQ(error_of(no_time),
            no_time.string() + ":1: no column 't'; the header has: demo, time, x, y");
  const fs::path twice = dir.write("c.csv", "demo,t,x,y,x\n1,0,1,2,3\n");
  EXPECT_EQ(error_of(twice), twice.string() + ":1: column 'x' appears twice (columns 3 and 5)");
}

TEST(DemonstrationFile, BadCellsNameLineAndColumn) {
  TempDir dir;
  const auto error_in_row = [&](const std::string& row) {
    return error_of(dir.write("bad.csv", "demo,t,x,y\n1,0,1,2\n" + row + "\n1,9,0,0\n"));
  };
  const std::string f = (dir.path() / "bad.csv").string();
  EXPECT_EQ(error_in_row("1,1,2,abc"), f + ":3: column 'y': 'abc' is not a number");
  EXPECT_EQ(error_in_row("1,1,nan,0"), f + ":3: column 'x': 'nan' is not a finite number");
  EXPECT_EQ(error_in_row("1,1,0,-inf"), f + ":3: column 'y': '-inf' is not a finite number");
  EXPECT_EQ(error_in_row("1,1,1e999,0"),
            f + ":3: column 'x': '1e999' is outside the range of a double");
  EXPECT_EQ(error_in_row("1,1, ,0"), f + ":3: column 'x': the cell is empty");
  EXPECT_EQ(error_in_row("1,1,0x10,0"), f + ":3: column 'x': '0x10' is not a number");
  EXPECT_EQ(error_in_row("1,one,0,0"), f + ":3: column 't': 'one' is not a number");
  EXPECT_EQ(error_in_row("1.5,1,0,0"), f + ":3: column 'demo': '1.5' is not an integer demo id");
  EXPECT_EQ(error_in_row("1,1,0"), f + ":3: 3 cells, but the header has 4 columns");
  EXPECT_EQ(error_in_row("1,1,0,0,0"), f + ":3: 5 cells, but the header has 4 columns");
}

TEST(DemonstrationFile, TimeMustIncreaseWithinADemo) {
  TempDir dir;
  const fs::path file = dir.write("t.csv",
                                  "demo,t,x,y\n"
                                  "1,0,0,0\n"
                                  "1,0.1,0,0\n"
                                  "2,0.05,0,0\n"  // another demo may go back in time
                                  "2,0.06,0,0\n"
                                  "1,0.1,0,0\n");
  EXPECT_EQ(error_of(file),
            file.string() + ":6: demo 1: t = 0.1 does not increase (line 3 has t = 0.1)");
  const fs::path back = dir.write("back.csv", "demo,t,x,y\n1,1,0,0\n1,0.5,0,0\n");
  EXPECT_EQ(error_of(back),
            back.string() + ":3: demo 1: t = 0.5 does not increase (line 2 has t = 1)");
}

TEST(DemonstrationFile, EmptyShortAndHugeFilesAreRefused) {
  TempDir dir;
  const fs::path empty = dir.write("empty.csv", "");
  EXPECT_EQ(error_of(empty), empty.string() + ": the file is empty; expected a header line");
  const fs::path blank = dir.write("blank.csv", "\n \r\n");
  EXPECT_EQ(error_of(blank), blank.string() + ": the file is empty; expected a header line");
  const fs::path header = dir.write("header.csv", "demo,t,x,y\r\n");
  EXPECT_EQ(error_of(header), header.string() + ": no data rows after the header (line 1)");
  const fs::path single = dir.write("single.csv", "demo,t,x,y\n1,0,0,0\n1,1,0,0\n2,0,0,0\n");
  EXPECT_EQ(error_of(single),
            single.string() + ":4: demo 2 has only 1 sample; at least 2 are needed");
  const fs::path missing = dir.path() / "missing.csv";
  EXPECT_EQ(error_of(missing), missing.string() + ": no such file");
  EXPECT_EQ(error_of(dir.path()), dir.path().string() + ": not a regular file");

  // Sparse, so the test writes almost nothing; refused from its size alone.
  const fs::path huge = dir.write("huge.csv", "demo,t,x,y\n");
  fs::resize_file(huge, (std::uintmax_t{256} << 20) + 1);
  EXPECT_EQ(error_of(huge),
            huge.string() + ": file is 268435457 bytes; the limit is 268435456 (256 MiB)");
}

TEST(DemonstrationFile, BadRequestsAreProgrammingErrors) {
  TempDir dir;
  const fs::path file = dir.write("a.csv", "demo,t,x,y\n1,0,1,2\n1,1,3,4\n");
  EXPECT_THROW(read_demonstrations(file, {}), std::invalid_argument);
  EXPECT_THROW(read_demonstrations(file, {"x", "y"}, {"x"}), std::invalid_argument);
  EXPECT_THROW(read_demonstrations(file, {"x", "x"}), std::invalid_argument);
}

TEST(DemonstrationFile, WriteThenReadIsBitExact) {
  TempDir dir;
  const DemonstrationSet set = make_set();
  const fs::path file = dir.path() / "out.csv";
  write_demonstrations(set, file);
  EXPECT_EQ(first_line(file), "demo,t,x,y,vx,vy");
  const DemonstrationSet back = read_demonstrations(file, {"x", "y"}, {"vx", "vy"});
  ASSERT_EQ(back.demos.size(), set.demos.size());
  for (std::size_t k = 0; k < set.demos.size(); ++k) {
    EXPECT_EQ(back.demos[k].id, set.demos[k].id);
    expect_same_bits(set.demos[k].time_s, back.demos[k].time_s, "time");
    expect_same_bits(set.demos[k].position, back.demos[k].position, "position");
    expect_same_bits(set.demos[k].velocity, back.demos[k].velocity, "velocity");
  }
  EXPECT_TRUE(std::signbit(back.demos[0].position(0, 0))) << "-0 survives";

  DemonstrationSet positions = set;
  for (auto& d : positions.demos) d.velocity.resize(0, 0);
  write_demonstrations(positions, file);  // replaces the file
  EXPECT_EQ(first_line(file), "demo,t,x,y");
  EXPECT_EQ(read_demonstrations(file, {"x", "y"}).demos[1].velocity.size(), 0);
  std::size_t entries = 0;
  for (const auto& e : fs::directory_iterator(dir.path())) {
    ++entries;
    EXPECT_EQ(e.path().filename(), "out.csv") << "no temporary file is left behind";
  }
  EXPECT_EQ(entries, 1u);
}

TEST(DemonstrationFile, WriteRefusesSetsItCouldNotReadBack) {
  TempDir dir;
  const fs::path file = dir.path() / "out.csv";
  const std::string f = file.string();
  const auto error_writing = [&](const DemonstrationSet& set) {
    try {
      write_demonstrations(set, file);
    } catch (const DemonstrationFileError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  DemonstrationSet set = make_set();
  set.demos[1].velocity.resize(0, 0);
  EXPECT_EQ(error_writing(set), f + ": demo 11: has no velocity, but the first demo has");
  set = make_set();
  set.demos[1].id = 4;
  EXPECT_EQ(error_writing(set), f + ": demo 4: the id is used by another demo");
  set = make_set();
  set.demos[0].position(1, 3) = std::numeric_limits<double>::infinity();
  EXPECT_EQ(error_writing(set), f + ": demo 4: a position is not finite");
  set = make_set();
  set.demos[0].time_s[5] = set.demos[0].time_s[4];
  EXPECT_EQ(error_writing(set).rfind(f + ": demo 4: time does not increase at sample 5", 0), 0u);
  set = make_set();
  set.demos[0].position.conservativeResize(2, 24);
  EXPECT_EQ(error_writing(set), f + ": demo 4: position is 2 x 24, expected 2 x 25");
  set = make_set();
  set.state_names = {"x", "vx"};
  EXPECT_EQ(error_writing(set), f + ": column name 'vx' would appear twice");
  set.state_names = {"x", "a,b"};
  EXPECT_EQ(error_writing(set), f + ": column name 'a,b' holds a comma, quote or line break");
  set.state_names = {"x", "t"};
  EXPECT_EQ(error_writing(set), f + ": column name 't' is reserved for the demo id or time");
  set = make_set();
  set.demos.clear();
  EXPECT_EQ(error_writing(set), f + ": the set has no demos");
  EXPECT_FALSE(fs::exists(file)) << "nothing is written for a refused set";
  EXPECT_THROW(write_demonstrations(make_set(), dir.path() / "no" / "dir.csv"),
               DemonstrationFileError);
}

TEST(Resample, InterpolatesLinearlyInTime) {
  DemonstrationSet set;
  set.state_names = {"x", "y"};
  set.frame = "table";
  Demonstration d;
  d.id = 5;
  d.time_s = Eigen::Vector3d(0.0, 1.0, 3.0);
  d.position.resize(2, 3);
  d.position << 0.0, 2.0, 3.0,  //
      1.0, 1.0, -1.0;
  d.velocity.resize(2, 3);
  d.velocity << 2.0, 0.5, 0.5,  //
      0.0, -1.0, -1.0;
  set.demos.push_back(d);

  const DemonstrationSet r = resample(set, 7);  // every 0.5 s
  EXPECT_EQ(r.state_names, set.state_names);
  EXPECT_EQ(r.frame, "table");
  ASSERT_EQ(r.demos.size(), 1u);
  const Demonstration& s = r.demos[0];
  EXPECT_EQ(s.id, 5);
  ASSERT_EQ(s.time_s.size(), 7);
  ASSERT_EQ(s.position.cols(), 7);
  ASSERT_EQ(s.velocity.cols(), 7);
  const double t[] = {0.0, 0.5, 1.0, 1.5, 2.0, 2.5, 3.0};
  const double x[] = {0.0, 1.0, 2.0, 2.25, 2.5, 2.75, 3.0};
  const double y[] = {1.0, 1.0, 1.0, 0.5, 0.0, -0.5, -1.0};
  const double vx[] = {2.0, 1.25, 0.5, 0.5, 0.5, 0.5, 0.5};
  const double vy[] = {0.0, -0.5, -1.0, -1.0, -1.0, -1.0, -1.0};
  for (Eigen::Index i = 0; i < 7; ++i) {
    EXPECT_DOUBLE_EQ(s.time_s[i], t[i]) << i;
    EXPECT_DOUBLE_EQ(s.position(0, i), x[i]) << i;
    EXPECT_DOUBLE_EQ(s.position(1, i), y[i]) << i;
    EXPECT_DOUBLE_EQ(s.velocity(0, i), vx[i]) << i;
    EXPECT_DOUBLE_EQ(s.velocity(1, i), vy[i]) << i;
  }
  // The ends are the original samples, exactly.
  EXPECT_EQ(s.time_s[6], 3.0);
  EXPECT_EQ(s.position(0, 6), 3.0);
  EXPECT_EQ(s.position(1, 0), 1.0);

  // Down to two points: just the ends; without velocity none is made up.
  set.demos[0].velocity.resize(0, 0);
  const Demonstration two = resample(set, 2).demos[0];
  EXPECT_EQ(two.time_s, Eigen::Vector2d(0.0, 3.0));
  EXPECT_EQ(two.position.col(1), Eigen::Vector2d(3.0, -1.0));
  EXPECT_EQ(two.velocity.size(), 0);
}

TEST(Resample, RefusesWhatItCannotInterpolate) {
  DemonstrationSet set = make_set();
  EXPECT_THROW(resample(set, 1), std::invalid_argument);
  set.demos[1].time_s[3] = set.demos[1].time_s[2];
  try {
    resample(set, 10);
    FAIL() << "a demo whose time stalls was resampled";
  } catch (const std::invalid_argument& e) {
    EXPECT_EQ(std::string(e.what()).rfind("resample: demo 11: time does not increase", 0), 0u)
        << e.what();
  }
  set = make_set();
  set.demos[0].velocity.resize(2, 3);
  EXPECT_THROW(resample(set, 10), std::invalid_argument);
}
