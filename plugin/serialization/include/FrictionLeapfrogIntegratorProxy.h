#ifndef OPENMM_SHELL_FRICTIONLEAPFROGINTEGRATORPROXY_H_
#define OPENMM_SHELL_FRICTIONLEAPFROGINTEGRATORPROXY_H_

/* -------------------------------------------------------------------------- *
 * OpenMMShell: elastic shells swollen by hydrostatic pressure                 *
 * -------------------------------------------------------------------------- */

#include "internal/windowsExportShell.h"
#include "openmm/serialization/SerializationProxy.h"

namespace OpenMMShell {

/**
 * This is a proxy for serializing FrictionLeapfrogIntegrator objects.
 */
class OPENMM_EXPORT_SHELL FrictionLeapfrogIntegratorProxy : public OpenMM::SerializationProxy {
public:
    FrictionLeapfrogIntegratorProxy();
    void serialize(const void* object, OpenMM::SerializationNode& node) const;
    void* deserialize(const OpenMM::SerializationNode& node) const;
};

} // namespace OpenMMShell

#endif /*OPENMM_SHELL_FRICTIONLEAPFROGINTEGRATORPROXY_H_*/
