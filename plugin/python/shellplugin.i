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
#include "ShellRecorder.h"
#include <climits>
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

/* A sequence of Python ints -> const std::vector<int>& (the recorder's triangles and springs). */
%typemap(in) const std::vector<int>& (std::vector<int> values) {
    PyObject* sequence = PySequence_Fast($input, "expected a sequence of integers");
    if (sequence == NULL)
        SWIG_fail;
    const Py_ssize_t size = PySequence_Fast_GET_SIZE(sequence);
    values.reserve(size);
    for (Py_ssize_t i = 0; i < size; i++) {
        const long value = PyLong_AsLong(PySequence_Fast_GET_ITEM(sequence, i));
        if ((value == -1 && PyErr_Occurred()) || value < INT_MIN || value > INT_MAX) {
            Py_DECREF(sequence);
            if (!PyErr_Occurred())
                PyErr_SetString(PyExc_OverflowError, "an index does not fit a 32-bit integer");
            SWIG_fail;
        }
        values.push_back((int) value);
    }
    Py_DECREF(sequence);
    $1 = &values;
}
%typemap(typecheck, precedence=SWIG_TYPECHECK_INT32_ARRAY) const std::vector<int>& {
    $1 = PySequence_Check($input) ? 1 : 0;
}
%typemap(doctype) const std::vector<int>& "list of int";
%typemap(doctype) bool "bool";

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

/* The classes come from the headers themselves, so their Doxygen comments become the Python
   docstrings (swig -doxygen, plugin/CMakeLists.txt).  The output arguments of the get...Parameters
   and getShellFeedback methods come back as tuples. */
#define OPENMM_EXPORT_SHELL
%typemap(doctype) OpenMM::Context& "openmm.Context";
%typemap(doctype) OpenMM::Force& "openmm.Force";
%typemap(doctype) OpenMM::Integrator& "openmm.Integrator";
%typemap(doctype) std::vector<double> "tuple of float";
%apply int& OUTPUT {int& gain, int& shell, int& particle1, int& particle2, int& particle3, int& spring};
%apply double& OUTPUT {double& p0, double& A0, double& Amax, double& stiffness, double& restLength};
%apply long long& OUTPUT {long long& onStep, long long& offStep};
%ignore OpenMMShell::ShellForce::ShellInfo;
%ignore OpenMMShell::ShellForce::TriangleInfo;
%ignore OpenMMShell::ShellForce::SpringInfo;
%ignore OpenMMShell::ShellForce::WindowInfo;
/* The recorder refers to its force: keep the force alive as long as the recorder. */
%pythonappend OpenMMShell::ShellRecorder::ShellRecorder %{
    self._force = force
%}
%rename(NativeFrictionLeapfrogIntegrator) OpenMMShell::FrictionLeapfrogIntegrator;

%extend OpenMMShell::ShellForce {
    /**
     * Get the ShellForce that an openmm.Force (e.g. from System.getForce()) is; raises
     * OpenMMException if it is not one.
     */
    static OpenMMShell::ShellForce& cast(OpenMM::Force& force) {
        OpenMMShell::ShellForce* result = dynamic_cast<OpenMMShell::ShellForce*>(&force);
        if (result == NULL)
            throw OpenMM::OpenMMException("ShellForce.cast: the Force is not a ShellForce");
        return *result;
    }
    /**
     * Whether an openmm.Force is a ShellForce.
     */
    static bool isinstance(OpenMM::Force& force) {
        return (dynamic_cast<OpenMMShell::ShellForce*>(&force) != NULL);
    }
}

%extend OpenMMShell::FrictionLeapfrogIntegrator {
    /**
     * Get the FrictionLeapfrogIntegrator that an openmm.Integrator is; raises OpenMMException
     * if it is not one.
     */
    static OpenMMShell::FrictionLeapfrogIntegrator& cast(OpenMM::Integrator& integrator) {
        OpenMMShell::FrictionLeapfrogIntegrator* result = dynamic_cast<OpenMMShell::FrictionLeapfrogIntegrator*>(&integrator);
        if (result == NULL)
            throw OpenMM::OpenMMException("NativeFrictionLeapfrogIntegrator.cast: the Integrator is not a FrictionLeapfrogIntegrator");
        return *result;
    }
    /**
     * Whether an openmm.Integrator is a FrictionLeapfrogIntegrator.
     */
    static bool isinstance(OpenMM::Integrator& integrator) {
        return (dynamic_cast<OpenMMShell::FrictionLeapfrogIntegrator*>(&integrator) != NULL);
    }
}

%include "ShellForce.h"
%include "FrictionLeapfrogIntegrator.h"
%include "ShellRecorder.h"
