// What koi fit warned about a bout, on the report page beside its parameters: the fit's own
// warnings (fit.warnings), and, for a fish holding station in a flow tank with no flow velocity
// given, the request for one (fit.whole_body.holds_station; the rule is koi::fit::holds_station).
#include "koi/plot.hpp"
#include "page.hpp"

using nlohmann::json;

namespace koi::report::detail {

void fit_notes_html(std::ostringstream& h, const Bout& b) {
  const json& f = b.fit;
  const bool flow_given = f.contains("flow_velocity_m_s") && f.at("flow_velocity_m_s").is_array();
  const bool holds = f.contains("whole_body") && f.at("whole_body").is_object() &&
                     f.at("whole_body").value("holds_station", false) == true;
  if (holds && !flow_given)
    h << "<p class=\"note\" id=\"flow-request-" << plot::xml_escape(b.name)
      << "\"><b>Flow velocity needed.</b> The fish holds station: its centre of mass hardly moves while its body wave "
         "travels, so it swims against a current the video does not show, and the speeds here are over the ground, "
         "not through the water. If this is a flow tank, rerun with the water's velocity: <code>koi run VIDEO -o DIR "
         "--flow-velocity VX VY</code> (or <code>koi fit ... --flow-velocity VX VY</code>), in m/s, image axes "
         "(x right, y down).</p>\n";
  if (!f.contains("warnings") || !f.at("warnings").is_array() || f.at("warnings").empty()) return;
  h << "<div class=\"note\" id=\"fit-warnings-" << plot::xml_escape(b.name) << "\"><b>The fit warned:</b><ul>";
  for (const json& w : f.at("warnings"))
    if (w.is_string()) h << "<li>" << plot::xml_escape(w.get<std::string>()) << "</li>";
  h << "</ul></div>\n";
}

}  // namespace koi::report::detail
