#include "core/mpeg4/fapu.hpp"

#include <cmath>
#include <cstdlib>
#include <sstream>

namespace ftd::mpeg4 {

double Fapus::of(Fapu unit) const {
    switch (unit) {
        case Fapu::IRISD: return irisd;
        case Fapu::ES: return es;
        case Fapu::ENS: return ens;
        case Fapu::MNS: return mns;
        case Fapu::MW: return mw;
        case Fapu::AU: return kAu;
        case Fapu::None: break;
    }
    std::abort();
}

Result<Fapus> measureFapus(const FeaturePoints &n) {
    struct Named {
        const char *name;
        const char *definition;
        double distance;
    };
    const Named d[] = {
        {"IRISD", "3.3.y - 3.1.y", n.at(3, 3).y - n.at(3, 1).y},
        {"ES", "3.5.x - 3.6.x", n.at(3, 5).x - n.at(3, 6).x},
        {"ENS", "9.15.y - 3.5.y", n.at(9, 15).y - n.at(3, 5).y},
        {"MNS", "2.2.y - 9.15.y", n.at(2, 2).y - n.at(9, 15).y},
        {"MW", "8.3.x - 8.4.x", n.at(8, 3).x - n.at(8, 4).x},
    };
    for (const Named &x : d) {
        if (!std::isfinite(x.distance) || x.distance <= 0.0) {
            std::ostringstream os;
            os << "neutral face is degenerate: " << x.name << " (" << x.definition
               << ", image coordinates) is " << x.distance << " px, must be > 0";
            return makeError(ErrorCode::Degenerate, os.str());
        }
    }
    Fapus f;
    f.irisd = d[0].distance / 1024.0;
    f.es = d[1].distance / 1024.0;
    f.ens = d[2].distance / 1024.0;
    f.mns = d[3].distance / 1024.0;
    f.mw = d[4].distance / 1024.0;
    return f;
}

}  // namespace ftd::mpeg4
