// The progress bar draws on a terminal only: redirected to a file or a pipe, stderr would collect
// every redraw ("\r[####....] 120/400 ...").
#include <fcntl.h>
#include <stdlib.h>
#include <unistd.h>

#include <cstdio>
#include <fstream>
#include <sstream>
#include <string>

#include <gtest/gtest.h>

#include "omni_topo_slam/core/progress.h"

using omni_topo_slam::ProgressBar;

namespace
{
/** @brief Points file descriptor 2 (stderr) at another file while it lives. */
class StderrTo
{
public:
  explicit StderrTo(int fd) : saved_(::dup(STDERR_FILENO))
  {
    std::fflush(stderr);
    ::dup2(fd, STDERR_FILENO);
  }
  ~StderrTo()
  {
    std::fflush(stderr);
    ::dup2(saved_, STDERR_FILENO);
    ::close(saved_);
  }

private:
  int saved_;
};

void runBar()
{
  ProgressBar bar(10, true);
  for (std::size_t i = 1; i <= 10; ++i)
    bar.update(i, "places");
  bar.finish();
}
}  // namespace

TEST(ProgressBar, DrawsNothingWhenStderrIsAFile)
{
  char path[] = "/tmp/progress_XXXXXX";
  const int fd = ::mkstemp(path);
  ASSERT_GE(fd, 0);
  {
    StderrTo redirect(fd);
    EXPECT_FALSE(ProgressBar(10, true).enabled());
    runBar();
  }
  ::close(fd);
  std::ifstream in(path);
  std::stringstream text;
  text << in.rdbuf();
  ::unlink(path);
  EXPECT_EQ(text.str(), "");
}

TEST(ProgressBar, DrawsOnATerminal)
{
  const int master = ::posix_openpt(O_RDWR | O_NOCTTY);
  ASSERT_GE(master, 0);
  ASSERT_EQ(::grantpt(master), 0);
  ASSERT_EQ(::unlockpt(master), 0);
  const int terminal = ::open(::ptsname(master), O_RDWR | O_NOCTTY);
  ASSERT_GE(terminal, 0);
  {
    StderrTo redirect(terminal);
    EXPECT_TRUE(ProgressBar(10, true).enabled());
    EXPECT_FALSE(ProgressBar(10, false).enabled());
    runBar();
  }
  ::close(terminal);
  std::string drawn;
  char buffer[4096];
  ::fcntl(master, F_SETFL, O_NONBLOCK);
  for (ssize_t n; (n = ::read(master, buffer, sizeof(buffer))) > 0;)
    drawn.append(buffer, static_cast<std::size_t>(n));
  ::close(master);
  EXPECT_NE(drawn.find("10/10"), std::string::npos) << drawn;
}
