// Uses the installed vcore core: fits a spline and prints its length.
#include <vcore/spline.hpp>

#include <cstdio>

int main() {
  vcore::Vec3List pts;
  for (int k = 0; k <= 10; ++k) pts.push_back(vcore::Vec3(0.5 * k, 0.0, 1.0));
  vcore::spline::FitConfig c;
  c.knot_span = 0.25;
  c.start_velocity = vcore::Vec3(2, 0, 0);
  c.end_velocity = vcore::Vec3(2, 0, 0);
  const auto s = vcore::spline::fit_waypoints(pts, c);
  const double len = s.arc_length();
  std::printf("consumer: spline of %d control points, length %.3f m\n", s.num_control_points(), len);
  return (len > 4.9 && len < 5.1) ? 0 : 1;
}
