#ifndef OPENMM_SHELL_STRICTPROPERTIES_H_
#define OPENMM_SHELL_STRICTPROPERTIES_H_

/* -------------------------------------------------------------------------- *
 * OpenMMShell: elastic shells swollen by hydrostatic pressure                 *
 * -------------------------------------------------------------------------- */

#include "openmm/OpenMMException.h"
#include "openmm/serialization/SerializationNode.h"
#include <charconv>
#include <initializer_list>
#include <string>
#include <system_error>
#include <utility>

namespace OpenMMShell {

/**
 * The attributes of one XML element, read strictly for the serialization proxies: the whole text must
 * be a number of the type asked for and fit it (OpenMM's SerializationNode reads "abc" as 0, "1e99" as 1
 * and an overflowing integer as its largest value).  Every refusal is a one-line OpenMMException that
 * names the element, the attribute and its text: "<where>: temperature=\"abc\" is not a number".
 * The values are then checked by the setters they are given to, through apply().
 * @private
 */
class StrictProperties {
public:
    /**
     * @param node   the element
     * @param where  how a message names it, e.g. "ShellForceProxy: Spring 3"
     */
    StrictProperties(const OpenMM::SerializationNode& node, std::string where) : node(node), where(std::move(where)) {
    }
    /**
     * A double (NaN and the infinities too, which the setters the proxies give them to refuse).
     */
    double getDouble(const std::string& name) const {
        return getNumber<double>(name, "is not a number", "does not fit a double");
    }
    /**
     * A 32-bit integer.
     */
    int getInt(const std::string& name) const {
        return getNumber<int>(name, "is not an integer", "does not fit a 32-bit integer");
    }
    /**
     * A 32-bit integer, or defaultValue when the element has no such attribute.
     */
    int getInt(const std::string& name, int defaultValue) const {
        return node.hasProperty(name) ? getInt(name) : defaultValue;
    }
    /**
     * A 64-bit integer.
     */
    long long getLong(const std::string& name) const {
        return getNumber<long long>(name, "is not an integer", "does not fit a 64-bit integer");
    }
    /**
     * Run set(), which gives values read from the attributes names to a setter; if the setter refuses them,
     * throw its message after "<where> (name=\"text\" ...): ".
     */
    template <class Setter>
    void apply(std::initializer_list<const char*> names, Setter set) const {
        try {
            set();
        }
        catch (const OpenMM::OpenMMException& e) {
            std::string read;
            for (const char* name : names)
                if (node.hasProperty(name))
                    read += std::string(read.empty() ? "" : " ")+name+"=\""+node.getStringProperty(name)+"\"";
            throw OpenMM::OpenMMException(where+" ("+read+"): "+e.what());
        }
    }
private:
    /** The whole text as a T (std::from_chars: no sign "+", no spaces, no hexadecimal), else refused as
     * notOne (not a T: "abc", "1e99" for an integer) or as tooLarge (beyond the range of a T). */
    template <class T>
    T getNumber(const std::string& name, const char* notOne, const char* tooLarge) const {
        const std::string text = node.getStringProperty(name); // OpenMM's one-line refusal when it is missing
        const char* end = text.data()+text.size();
        T value = 0;
        const std::from_chars_result result = std::from_chars(text.data(), end, value);
        if (result.ptr != end || result.ec == std::errc::invalid_argument)
            refuse(name, text, notOne);
        if (result.ec == std::errc::result_out_of_range)
            refuse(name, text, tooLarge);
        return value;
    }
    void refuse(const std::string& name, const std::string& text, const std::string& why) const {
        throw OpenMM::OpenMMException(where+": "+name+"=\""+text+"\" "+why);
    }
    const OpenMM::SerializationNode& node;
    const std::string where;
};

} // namespace OpenMMShell

#endif /*OPENMM_SHELL_STRICTPROPERTIES_H_*/
