#ifndef OPENMM_SHELL_SHELLCHECKS_H_
#define OPENMM_SHELL_SHELLCHECKS_H_

/* -------------------------------------------------------------------------- *
 * OpenMMShell: elastic shells swollen by hydrostatic pressure                 *
 * -------------------------------------------------------------------------- */

#include "openmm/OpenMMException.h"
#include <climits>
#include <cmath>
#include <sstream>
#include <string>

namespace OpenMMShell {

/**
 * A number as a message shows it: 17 significant digits, so that it reads back exactly.
 * @private
 */
inline std::string formatValue(double x) {
    std::stringstream s;
    s.precision(17);
    s << x;
    return s.str();
}

/**
 * The sign a checked value must have (besides being finite).
 * @private
 */
enum class Sign { Any, NonNegative, Positive };

/**
 * Return value if it is finite and has the sign required; otherwise throw the one-line
 * OpenMMException "<where>: <what> must be finite[ and positive | and non-negative], not <value>".
 * Every floating-point argument of the API goes through here (NaN and inf fail every test).
 * @private
 */
inline double checkValue(double value, Sign sign, const std::string& where, const std::string& what) {
    const bool signOk = (sign == Sign::Any || value > 0 || (sign == Sign::NonNegative && value == 0));
    if (!std::isfinite(value) || !signOk)
        throw OpenMM::OpenMMException(where+": "+what+" must be finite"+
                                      (sign == Sign::Positive ? " and positive" : sign == Sign::NonNegative ? " and non-negative" : "")+
                                      ", not "+formatValue(value));
    return value;
}

/**
 * Return index if 0 <= index <= INT_MAX; otherwise throw "<where>: <what> <index> is negative" or
 * "... does not fit a 32-bit index".  Index arithmetic is done in 64 bits and checked here.
 * @private
 */
inline int checkIndex32(long long index, const std::string& where, const std::string& what) {
    if (index < 0)
        throw OpenMM::OpenMMException(where+": "+what+" "+std::to_string(index)+" is negative");
    if (index > INT_MAX)
        throw OpenMM::OpenMMException(where+": "+what+" "+std::to_string(index)+" does not fit a 32-bit index (at most "+std::to_string(INT_MAX)+")");
    return static_cast<int>(index);
}

} // namespace OpenMMShell

#endif /*OPENMM_SHELL_SHELLCHECKS_H_*/
