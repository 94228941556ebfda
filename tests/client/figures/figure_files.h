#pragma once
// The figure tests' readers: a PNG's pixels (libpng's simplified API) and a file's text, so that a
// test checks the picture gnuplot drew (its size, its colours, its legend's text in the SVG), not
// the commands it was given.

#include <gtest/gtest.h>
#include <png.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <regex>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "client/figures/plots.h"

namespace armbench::client::figure_test {

// A figure test's own scratch folder (`prefix`, the test's name, the pid), removed unless the
// test failed; the test is skipped without gnuplot.
class FigureFolderTest : public ::testing::Test {
 protected:
  explicit FigureFolderTest(std::string prefix) : prefix_(std::move(prefix)) {}
  void SetUp() override {
    if (FindGnuplot().empty()) GTEST_SKIP() << "no gnuplot";
    dir_ = std::filesystem::temp_directory_path() /
           (prefix_ + ::testing::UnitTest::GetInstance()->current_test_info()->name() + "_" +
            std::to_string(::getpid()));
    std::filesystem::remove_all(dir_);
  }
  void TearDown() override {
    if (!HasFailure()) std::filesystem::remove_all(dir_);
  }
  std::filesystem::path dir_;

 private:
  std::string prefix_;
};

// A PNG's pixels, RGB, row by row.
struct Image {
  int width{0}, height{0};
  std::vector<unsigned char> rgb;
  // The pixels of colour `hex` ("#0072b2") in rows [top, bottom) and columns [left, right)
  // (-1: to the last).
  int Count(const std::string& hex, int top = 0, int bottom = -1, int left = 0,
            int right = -1) const {
    const unsigned value = static_cast<unsigned>(std::stoul(hex.substr(1), nullptr, 16));
    const unsigned char r = value >> 16 & 0xff, g = value >> 8 & 0xff, b = value & 0xff;
    int n = 0;
    for (int y = top; y < (bottom < 0 ? height : bottom); ++y) {
      for (int x = left; x < (right < 0 ? width : right); ++x) {
        const unsigned char* p = &rgb[3 * (static_cast<std::size_t>(y) * width + x)];
        n += p[0] == r && p[1] == g && p[2] == b;
      }
    }
    return n;
  }
};

inline Image ReadPng(const std::filesystem::path& path) {
  png_image png{};
  png.version = PNG_IMAGE_VERSION;
  Image image;
  if (!png_image_begin_read_from_file(&png, path.c_str())) return image;
  png.format = PNG_FORMAT_RGB;
  image.rgb.resize(PNG_IMAGE_SIZE(png));
  if (!png_image_finish_read(&png, nullptr, image.rgb.data(), 0, nullptr)) return {};
  image.width = static_cast<int>(png.width);
  image.height = static_cast<int>(png.height);
  return image;
}

inline std::string ReadText(const std::filesystem::path& path) {
  std::ifstream in(path);
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

// The texts of an SVG's <text> elements, trimmed (gnuplot writes each in one tspan, or bare; a
// title of several lines as a text per line).
inline std::set<std::string> SvgTexts(const std::string& svg) {
  std::set<std::string> out;
  const std::regex text(R"(<text[^>]*>(?:<tspan[^>]*>)?([^<]*)<)");
  for (auto it = std::sregex_iterator(svg.begin(), svg.end(), text); it != std::sregex_iterator();
       ++it) {
    std::string t = (*it)[1].str();
    t.erase(0, t.find_first_not_of(' '));
    t.erase(t.find_last_not_of(' ') + 1);
    out.insert(t);
  }
  return out;
}

}  // namespace armbench::client::figure_test
