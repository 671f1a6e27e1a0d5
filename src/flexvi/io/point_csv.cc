#include "flexvi/io/point_csv.h"

#include <cctype>
#include <cmath>
#include <sstream>

#include "flexvi/core/error.h"
#include "flexvi/core/text.h"

namespace flexvi {

std::vector<std::pair<Eigen::Vector2d, Eigen::Vector2d>> ParsePointPairsCsv(const std::string& text,
                                                                           const std::string& source) {
  std::vector<std::pair<Eigen::Vector2d, Eigen::Vector2d>> out;
  std::istringstream in(text);
  std::string line;
  int n = 0;
  bool first = true;
  while (std::getline(in, line)) {
    ++n;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    size_t start = line.find_first_not_of(" \t");
    if (start == std::string::npos || line[start] == '#') continue;
    const std::string where = Quote(source) + " line " + std::to_string(n);
    if (first && std::isalpha(static_cast<unsigned char>(line[start]))) {
      first = false;  // A header of column names.
      continue;
    }
    first = false;
    std::vector<std::string> fields;
    if (line.find(',') != std::string::npos) {
      std::stringstream ss(line);
      std::string f;
      while (std::getline(ss, f, ',')) fields.push_back(f);
      if (line.back() == ',') fields.push_back("");
    } else {
      std::istringstream ss(line);
      std::string f;
      while (ss >> f) fields.push_back(f);
    }
    Require(fields.size() == 4, where + " has " + std::to_string(fields.size()) +
                                    " fields, not the four numbers xl,yl,xr,yr: " + Quote(line));
    double v[4];
    for (int i = 0; i < 4; ++i)
      Require(ParseFiniteDouble(fields[i], &v[i]) && std::abs(v[i]) < 1e7,
              where + ": " + Quote(fields[i]) + " is not a pixel coordinate (a finite number)");
    out.emplace_back(Eigen::Vector2d(v[0], v[1]), Eigen::Vector2d(v[2], v[3]));
  }
  return out;
}

}  // namespace flexvi
