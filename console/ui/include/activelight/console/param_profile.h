// Terrain profiles: named sets of parameter values saved as JSON files, and
// conversions between ParamValue and QVariant used by the tuning controls.
#pragma once

#include "activelight/base/status.h"

#include <QByteArray>
#include <QString>
#include <QStringList>
#include <QVariant>

#include <vector>

namespace activelight::proto {
class ParamDescriptor;
class ParamValue;
}  // namespace activelight::proto

namespace activelight::console {

// File format (UTF-8 JSON):
//   {"format": "activelight-terrain-profile", "version": 1, "name": "sand",
//    "values": {"segment.hsv.hue_low": 170, "detector.method": "lattice", ...}}
// Numbers are written as JSON numbers, booleans as booleans, enum choices and
// strings as strings.
struct ParamProfile {
    QString name;
    std::vector<proto::ParamValue> values;
    QStringList skipped;  // keys in the file the agent does not describe
};

QByteArray profileToJson(const QString& name, const std::vector<proto::ParamValue>& values);

// Parses a profile and types each value by its descriptor. Fails on invalid
// JSON, a wrong format tag, or a value of the wrong JSON type (the message
// names the key and the expected type); unknown keys go to `skipped`.
Expected<ParamProfile> profileFromJson(const QByteArray& json,
                                       const std::vector<proto::ParamDescriptor>& descriptors);

// ParamValue <-> QVariant (double, qlonglong, bool or QString).
QVariant paramToVariant(const proto::ParamValue& value);
proto::ParamValue variantToParam(const QString& name, const QVariant& value, int paramType);

// A file name for a profile name: letters, digits, '-', '_' kept, others '_'.
QString profileFileName(const QString& name);

}  // namespace activelight::console
