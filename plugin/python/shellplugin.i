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

/* cast() returns a view: a proxy of the same C++ object that never owns it.  It keeps its argument
   (_cast_source) alive, and its thisown is its source's (through any cast of a cast), so that whoever
   owns the object (the argument, e.g. a deserialized Force, or OpenMM: a System, a Context's integrator)
   keeps owning it: System.addForce(ShellForce.cast(XmlSerializer.deserialize(xml))) moves the ownership
   of the source to the System, and a view that goes away frees nothing. */
%pythonappend OpenMMShell::ShellForce::cast %{
    val._cast_source = force
%}
%pythonappend OpenMMShell::FrictionLeapfrogIntegrator::cast %{
    val._cast_source = integrator
%}
%pythoncode %{
def _view_thisown(self):
    """Whether Python owns the C++ object: for a view returned by cast(), whether its source does."""
    source = self.__dict__.get("_cast_source")
    return self.this.own() if source is None else source.thisown


def _set_view_thisown(self, value):
    source = self.__dict__.get("_cast_source")
    if source is None:
        self.this.own(value)
    else:
        source.thisown = value


def _view_copy(self, memo=None):
    """An independent object with the same parameters: a view of an owned clone (XmlSerializer.clone),
    which the copy owns through it."""
    return type(self).cast(openmm.XmlSerializer.clone(self))
%}
%define CAST_VIEW(cls)
%extend cls {
%pythoncode %{
    thisown = property(_view_thisown, _set_view_thisown, doc="Whether Python owns the C++ object (a cast view: its source)")
    __copy__ = __deepcopy__ = _view_copy
%}
}
%enddef
CAST_VIEW(OpenMMShell::ShellForce)
CAST_VIEW(OpenMMShell::FrictionLeapfrogIntegrator)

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
     * OpenMMException if it is not one.  The result is a view of the same C++ object: it keeps the
     * argument alive and owns the object exactly when the argument does (thisown is the argument's).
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
     * Get the FrictionLeapfrogIntegrator that an openmm.Integrator (e.g. from Context.getIntegrator())
     * is; raises OpenMMException if it is not one.  The result is a view of the same C++ object: it keeps
     * the argument alive and owns the object exactly when the argument does (thisown is the argument's).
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
