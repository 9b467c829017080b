scenelabel_library(util
  SOURCES error.cc fault.cc text.cc fs.cc log.cc progress.cc
  DEPS Threads::Threads)
scenelabel_test(util_test SOURCES util_test.cc DEPS scenelabel_util)
