/* SWIG interface of the OpenMMShell plugin: ShellForce and FrictionLeapfrogIntegrator as
 * ordinary openmm.Force / openmm.Integrator subclasses.  Needs SWIG 4.5 (the runtime version of
 * the openmm wheel's own wrapper). */

%module shellplugin

%import(module="openmm") "swig/OpenMMSwigHeaders.i"
%include "swig/typemaps.i"
%include "typemaps.i"

%{
#include "OpenMM.h"
#include "OpenMMAmoeba.h"
#include "OpenMMDrude.h"
#include "openmm/RPMDIntegrator.h"
#include "openmm/RPMDMonteCarloBarostat.h"
#include "ShellForce.h"
#include "FrictionLeapfrogIntegrator.h"
#include <vector>
%}

%pythoncode %{
import openmm
%}

/* C++ exceptions become openmm.OpenMMException, as in the openmm module itself. */
%exception {
    try {
        $action
    } catch (std::exception &e) {
        PyObject* module = PyImport_ImportModule("openmm");
        PyObject* exceptionType = (module != NULL ? PyObject_GetAttrString(module, "OpenMMException") : NULL);
        PyErr_Clear();
        PyErr_SetString(exceptionType != NULL ? exceptionType : PyExc_Exception, e.what());
        Py_XDECREF(exceptionType);
        Py_XDECREF(module);
        SWIG_fail;
    }
}

/* std::vector<double> returned by value -> tuple of floats. */
%typemap(out) std::vector<double> {
    $result = PyTuple_New($1.size());
    for (size_t i = 0; i < $1.size(); i++)
        PyTuple_SET_ITEM($result, i, PyFloat_FromDouble($1[i]));
}

/* Several output arguments -> a tuple. */
%define OUTPUT_TUPLE(method)
%pythonappend method %{
    val = tuple(val)
%}
%enddef

OUTPUT_TUPLE(OpenMMShell::ShellForce::getShellFeedback)
OUTPUT_TUPLE(OpenMMShell::ShellForce::getTriangleParameters)
OUTPUT_TUPLE(OpenMMShell::ShellForce::getSpringParameters)
OUTPUT_TUPLE(OpenMMShell::ShellForce::getWindowParameters)

/* cast(): the result refers to the same C++ object.  If the argument owned it (e.g. the result of
   XmlSerializer.deserialize), the result takes the ownership over, so ShellForce.cast(XmlSerializer.deserialize(xml))
   is safe; the result also keeps the argument alive. */
%pythonappend OpenMMShell::ShellForce::cast %{
    if force.thisown:
        force.thisown = False
        val.thisown = True
    val._cast_source = force
%}
%pythonappend OpenMMShell::FrictionLeapfrogIntegrator::cast %{
    if integrator.thisown:
        integrator.thisown = False
        val.thisown = True
    val._cast_source = integrator
%}

namespace OpenMMShell {

class ShellForce : public OpenMM::Force {
public:
    enum SpringLaw {
        Cubic = 0,
        Hookean = 1
    };
    ShellForce();

    int getNumShells() const;
    int getNumTriangles() const;
    int getNumSprings() const;
    int getNumWindows() const;

    int addShell(double pressure);
    void setShellPressure(int shell, double pressure);
    double getShellPressure(int shell) const;
    void setShellFeedback(int shell, int gain, double p0, double A0, double Amax);
    %apply int& OUTPUT {int& gain};
    %apply double& OUTPUT {double& p0};
    %apply double& OUTPUT {double& A0};
    %apply double& OUTPUT {double& Amax};
    void getShellFeedback(int shell, int& gain, double& p0, double& A0, double& Amax) const;
    %clear int& gain;
    %clear double& p0;
    %clear double& A0;
    %clear double& Amax;

    int addTriangle(int shell, int particle1, int particle2, int particle3);
    int addShellCopies(int shell, int copies, int particleStride);
    %apply int& OUTPUT {int& shell};
    %apply int& OUTPUT {int& particle1};
    %apply int& OUTPUT {int& particle2};
    %apply int& OUTPUT {int& particle3};
    void getTriangleParameters(int index, int& shell, int& particle1, int& particle2, int& particle3) const;
    %clear int& shell;
    %clear int& particle3;

    int addSpring(int particle1, int particle2, double stiffness, double restLength);
    %apply double& OUTPUT {double& stiffness};
    %apply double& OUTPUT {double& restLength};
    void getSpringParameters(int index, int& particle1, int& particle2, double& stiffness, double& restLength) const;
    %clear int& particle1;
    %clear int& particle2;
    %clear double& stiffness;
    %clear double& restLength;
    void setSpringParameters(int index, int particle1, int particle2, double stiffness, double restLength);

    OpenMMShell::ShellForce::SpringLaw getSpringLaw() const;
    void setSpringLaw(OpenMMShell::ShellForce::SpringLaw law);

    void setExcitation(double excitedStiffness, double lengthFactor);
    double getExcitedStiffness() const;
    double getExcitedLengthFactor() const;

    int addWindow(int spring, long long onStep, long long offStep);
    %apply int& OUTPUT {int& spring};
    %apply long long& OUTPUT {long long& onStep};
    %apply long long& OUTPUT {long long& offStep};
    void getWindowParameters(int index, int& spring, long long& onStep, long long& offStep) const;
    %clear int& spring;
    %clear long long& onStep;
    %clear long long& offStep;
    void clearWindows();

    void updateParametersInContext(OpenMM::Context& context);
    std::vector<double> getShellAreas(OpenMM::Context& context) const;
    std::vector<double> getShellPressures(OpenMM::Context& context) const;
    bool usesPeriodicBoundaryConditions() const;

    %extend {
        /* Cast an openmm.Force (e.g. from System.getForce()) that is a ShellForce to one. */
        static OpenMMShell::ShellForce& cast(OpenMM::Force& force) {
            OpenMMShell::ShellForce* result = dynamic_cast<OpenMMShell::ShellForce*>(&force);
            if (result == NULL)
                throw OpenMM::OpenMMException("ShellForce.cast: the Force is not a ShellForce");
            return *result;
        }
        static bool isinstance(OpenMM::Force& force) {
            return (dynamic_cast<OpenMMShell::ShellForce*>(&force) != NULL);
        }
    }
};

%rename(NativeFrictionLeapfrogIntegrator) FrictionLeapfrogIntegrator;

class FrictionLeapfrogIntegrator : public OpenMM::Integrator {
public:
    FrictionLeapfrogIntegrator(double stepSize, double friction);
    double getFriction() const;
    void setFriction(double friction);
    double getTemperature() const;
    void setTemperature(double temperature);
    long long getNoiseSeed() const;
    void setNoiseSeed(long long seed);
    virtual void step(int steps);

    %extend {
        /* Cast an openmm.Integrator that is a FrictionLeapfrogIntegrator to one. */
        static OpenMMShell::FrictionLeapfrogIntegrator& cast(OpenMM::Integrator& integrator) {
            OpenMMShell::FrictionLeapfrogIntegrator* result = dynamic_cast<OpenMMShell::FrictionLeapfrogIntegrator*>(&integrator);
            if (result == NULL)
                throw OpenMM::OpenMMException("NativeFrictionLeapfrogIntegrator.cast: the Integrator is not a FrictionLeapfrogIntegrator");
            return *result;
        }
        static bool isinstance(OpenMM::Integrator& integrator) {
            return (dynamic_cast<OpenMMShell::FrictionLeapfrogIntegrator*>(&integrator) != NULL);
        }
    }
};

} // namespace OpenMMShell
