// Terrain profile JSON files and ParamValue conversions.
#include "activelight/console/param_profile.h"

#include "activelight.pb.h"

#include <QJsonDocument>
#include <QJsonObject>
#include <QJsonValue>

#include <algorithm>
#include <cmath>

namespace activelight::console {
namespace {

constexpr const char* kFormatTag = "activelight-terrain-profile";

QJsonValue toJson(const proto::ParamValue& v)
{
    switch (v.value_case()) {
    case proto::ParamValue::kDoubleValue: return v.double_value();
    case proto::ParamValue::kIntValue: return static_cast<qint64>(v.int_value());
    case proto::ParamValue::kBoolValue: return v.bool_value();
    case proto::ParamValue::kStringValue: return QString::fromStdString(v.string_value());
    default: return QJsonValue();
    }
}

Status typedValue(const proto::ParamDescriptor& d, const QJsonValue& json, proto::ParamValue& out)
{
    const QString key = QString::fromStdString(d.name());
    out.set_name(d.name());
    switch (d.type()) {
    case proto::PARAM_TYPE_DOUBLE:
        if (!json.isDouble()) {
            return Status::error(QStringLiteral("%1: expected a number").arg(key).toStdString());
        }
        out.set_double_value(json.toDouble());
        return Status::ok();
    case proto::PARAM_TYPE_INT: {
        const double v = json.toDouble();
        if (!json.isDouble() || std::floor(v) != v) {
            return Status::error(QStringLiteral("%1: expected an integer").arg(key).toStdString());
        }
        out.set_int_value(static_cast<std::int64_t>(v));
        return Status::ok();
    }
    case proto::PARAM_TYPE_BOOL:
        if (!json.isBool()) {
            return Status::error(QStringLiteral("%1: expected true or false").arg(key).toStdString());
        }
        out.set_bool_value(json.toBool());
        return Status::ok();
    case proto::PARAM_TYPE_ENUM:
    case proto::PARAM_TYPE_STRING:
        if (!json.isString()) {
            return Status::error(QStringLiteral("%1: expected a string").arg(key).toStdString());
        }
        out.set_string_value(json.toString().toStdString());
        return Status::ok();
    default:
        return Status::error(QStringLiteral("%1: the agent gave this parameter no type").arg(key).toStdString());
    }
}

}  // namespace

QByteArray profileToJson(const QString& name, const std::vector<proto::ParamValue>& values)
{
    QJsonObject valueObject;
    for (const auto& v : values) {
        valueObject.insert(QString::fromStdString(v.name()), toJson(v));
    }
    QJsonObject root;
    root.insert(QStringLiteral("format"), QString::fromLatin1(kFormatTag));
    root.insert(QStringLiteral("version"), 1);
    root.insert(QStringLiteral("name"), name);
    root.insert(QStringLiteral("values"), valueObject);
    return QJsonDocument(root).toJson(QJsonDocument::Indented);
}

Expected<ParamProfile> profileFromJson(const QByteArray& json, const std::vector<proto::ParamDescriptor>& descriptors)
{
    QJsonParseError error;
    const QJsonDocument doc = QJsonDocument::fromJson(json, &error);
    if (doc.isNull() || !doc.isObject()) {
        return Status::error("not a JSON object: " + error.errorString().toStdString());
    }
    const QJsonObject root = doc.object();
    if (root.value(QStringLiteral("format")).toString() != QLatin1String(kFormatTag)) {
        return Status::error(std::string("\"format\" must be \"") + kFormatTag + "\"");
    }
    if (root.value(QStringLiteral("version")).toInt() != 1) {
        return Status::error("\"version\" must be 1");
    }
    if (!root.value(QStringLiteral("values")).isObject()) {
        return Status::error("\"values\" must be an object of parameter name to value");
    }
    ParamProfile profile;
    profile.name = root.value(QStringLiteral("name")).toString();
    const QJsonObject values = root.value(QStringLiteral("values")).toObject();
    for (auto it = values.begin(); it != values.end(); ++it) {
        const std::string key = it.key().toStdString();
        const auto d = std::find_if(descriptors.begin(), descriptors.end(),
                                    [&](const proto::ParamDescriptor& p) { return p.name() == key; });
        if (d == descriptors.end()) {
            profile.skipped << it.key();
            continue;
        }
        proto::ParamValue v;
        if (Status s = typedValue(*d, it.value(), v); !s) {
            return s;
        }
        profile.values.push_back(std::move(v));
    }
    return profile;
}

QVariant paramToVariant(const proto::ParamValue& value)
{
    switch (value.value_case()) {
    case proto::ParamValue::kDoubleValue: return value.double_value();
    case proto::ParamValue::kIntValue: return QVariant::fromValue<qlonglong>(value.int_value());
    case proto::ParamValue::kBoolValue: return value.bool_value();
    case proto::ParamValue::kStringValue: return QString::fromStdString(value.string_value());
    default: return {};
    }
}

proto::ParamValue variantToParam(const QString& name, const QVariant& value, int paramType)
{
    proto::ParamValue out;
    out.set_name(name.toStdString());
    switch (paramType) {
    case proto::PARAM_TYPE_DOUBLE: out.set_double_value(value.toDouble()); break;
    case proto::PARAM_TYPE_INT: out.set_int_value(value.toLongLong()); break;
    case proto::PARAM_TYPE_BOOL: out.set_bool_value(value.toBool()); break;
    default: out.set_string_value(value.toString().toStdString()); break;
    }
    return out;
}

QString profileFileName(const QString& name)
{
    QString out;
    for (const QChar c : name.trimmed()) {
        out += (c.isLetterOrNumber() || c == u'-' || c == u'_') ? c : QChar(u'_');
    }
    return (out.isEmpty() ? QStringLiteral("profile") : out) + QStringLiteral(".json");
}

}  // namespace activelight::console
