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

/* std::vector<long long> and std::vector<bool> returned by value (the recorder's steps and flags) -> tuples
   of ints and of bools. */
%typemap(out) std::vector<long long> {
    $result = PyTuple_New($1.size());
    for (size_t i = 0; i < $1.size(); i++)
        PyTuple_SET_ITEM($result, i, PyLong_FromLongLong($1[i]));
}
%typemap(out) std::vector<bool> {
    $result = PyTuple_New($1.size());
    for (size_t i = 0; i < $1.size(); i++)
        PyTuple_SET_ITEM($result, i, PyBool_FromLong($1[i]));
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

/* NumPy arrays -> the flat vectors of ShellForce.addTriangles and addSprings.  Anything numpy.asarray
   takes is read through the buffer protocol, without a Python object per value, so a shell of 10^6
   vertices is one call each.  The shape and the type of the values are checked here (one-line
   ValueError / TypeError naming the argument), the values themselves by the C++ method. */
%{
#include <cstdint>
#include <cstring>
#include <string>
#include <type_traits>

/* A buffer's shape as Python writes it: "(5, 2)", "(7,)". */
static std::string shellShape(const Py_buffer& view) {
    std::string text = "(";
    for (int i = 0; i < view.ndim; i++)
        text += (i > 0 ? ", " : "")+std::to_string(view.shape[i]);
    return text+(view.ndim == 1 ? ",)" : ")");
}

/* The kind of a buffer's values in the host's byte order: 'i' signed or 'u' unsigned integers, 'f'
   floating point; 0 for anything else (booleans, complex, another byte order). */
static char shellKind(const Py_buffer& view) {
    const uint16_t one = 1;
    const bool little = (*reinterpret_cast<const char*>(&one) == 1);
    const char* format = (view.format == NULL ? "B" : view.format);
    if (*format == '@' || *format == '=' || (*format == '<' && little) || ((*format == '>' || *format == '!') && !little))
        format++;
    if (format[0] == 0 || format[1] != 0)
        return 0;
    if (std::strchr("bhilqn", format[0]) != NULL)
        return 'i';
    if (std::strchr("BHILQN", format[0]) != NULL)
        return 'u';
    return (format[0] == 'f' || format[0] == 'd') ? 'f' : 0;
}

/* One value x of an array stored as a particle index (an integer that fits 32 bits) or as a number;
   false with a Python exception set otherwise. */
static bool shellRefuse(PyObject* type, const std::string& message) {
    PyErr_SetString(type, message.c_str());
    return false;
}
template <class S>
static bool shellStore(int& out, S x, const std::string& where, Py_ssize_t row, Py_ssize_t column) {
    if (std::is_floating_point<S>::value)
        return shellRefuse(PyExc_TypeError, where+" must hold integers (particle indices), not floating-point numbers");
    if ((std::is_signed<S>::value && (long long) x < INT_MIN) || (x > 0 && (unsigned long long) x > (unsigned long long) INT_MAX))
        return shellRefuse(PyExc_ValueError, where+"["+std::to_string(row)+", "+std::to_string(column)+"] = "+std::to_string(x)+
                                             " does not fit a 32-bit index");
    out = (int) x;
    return true;
}
template <class S>
static bool shellStore(double& out, S x, const std::string&, Py_ssize_t, Py_ssize_t) {
    out = (double) x;
    return true;
}

/* Copy a buffer of values of type S, `width` a row, into values, row after row. */
template <class S, class T>
static bool shellCopy(const Py_buffer& view, Py_ssize_t width, const std::string& where, std::vector<T>& values) {
    const Py_ssize_t rows = view.shape[0], rowStride = view.strides[0], columnStride = (view.ndim == 2 ? view.strides[1] : 0);
    const char* data = static_cast<const char*>(view.buf);
    values.resize(rows*width);
    for (Py_ssize_t i = 0; i < rows; i++)
        for (Py_ssize_t j = 0; j < width; j++) {
            S x;
            std::memcpy(&x, data+i*rowStride+j*columnStride, sizeof(S));
            if (!shellStore(values[i*width+j], x, where, i, j))
                return false;
        }
    return true;
}

/* Read `input` (an array, or anything numpy.asarray takes) of shape (n, columns), or (n,) for columns 0,
   into `values`, row after row; false with a one-line Python exception set ("<method>: <name> ...") otherwise. */
template <class T>
static bool shellReadArray(PyObject* input, const char* method, const char* name, int columns, std::vector<T>& values) {
    const std::string where = std::string(method)+": "+name;
    PyObject* numpy = PyImport_ImportModule("numpy");
    PyObject* array = (numpy == NULL ? NULL : PyObject_CallMethod(numpy, "asarray", "O", input));
    Py_XDECREF(numpy);
    Py_buffer view;
    if (array == NULL || PyObject_GetBuffer(array, &view, PyBUF_RECORDS_RO) != 0) {
        Py_XDECREF(array);
        return false;
    }
    const Py_ssize_t width = (columns > 0 ? columns : 1);
    const char kind = shellKind(view);
    const int size = view.itemsize;
    bool ok = false, typed = true;
    if (columns > 0 ? (view.ndim != 2 || view.shape[1] != columns) : view.ndim != 1)
        shellRefuse(PyExc_ValueError, where+" must have shape "+(columns > 0 ? "(n, "+std::to_string(columns)+")" : std::string("(n,)"))+
                                      ", not "+shellShape(view));
    else if (kind == 'i' && size == 8) ok = shellCopy<int64_t>(view, width, where, values);
    else if (kind == 'i' && size == 4) ok = shellCopy<int32_t>(view, width, where, values);
    else if (kind == 'i' && size == 2) ok = shellCopy<int16_t>(view, width, where, values);
    else if (kind == 'i' && size == 1) ok = shellCopy<int8_t>(view, width, where, values);
    else if (kind == 'u' && size == 8) ok = shellCopy<uint64_t>(view, width, where, values);
    else if (kind == 'u' && size == 4) ok = shellCopy<uint32_t>(view, width, where, values);
    else if (kind == 'u' && size == 2) ok = shellCopy<uint16_t>(view, width, where, values);
    else if (kind == 'u' && size == 1) ok = shellCopy<uint8_t>(view, width, where, values);
    else if (kind == 'f' && size == 8) ok = shellCopy<double>(view, width, where, values);
    else if (kind == 'f' && size == 4) ok = shellCopy<float>(view, width, where, values);
    else
        typed = false;
    if (!typed)
        shellRefuse(PyExc_TypeError, where+" must hold numbers (in the host's byte order), not values of format '"+
                                     std::string(view.format == NULL ? "B" : view.format)+"'");
    PyBuffer_Release(&view);
    Py_DECREF(array);
    return ok;
}
%}
%define SHELL_ARRAY_ARGUMENT(TYPE, NAME, COLUMNS, METHOD, DOCTYPE)
%typemap(in) const std::vector<TYPE>& NAME (std::vector<TYPE> values) {
    if (!shellReadArray<TYPE>($input, METHOD, #NAME, COLUMNS, values))
        SWIG_fail;
    $1 = &values;
}
%typemap(doctype) const std::vector<TYPE>& NAME DOCTYPE;
%enddef
SHELL_ARRAY_ARGUMENT(int, triangleParticles, 3, "ShellForce.addTriangles", "numpy.ndarray of int")
SHELL_ARRAY_ARGUMENT(int, springParticles, 2, "ShellForce.addSprings", "numpy.ndarray of int")
SHELL_ARRAY_ARGUMENT(double, stiffness, 0, "ShellForce.addSprings", "numpy.ndarray of float")
SHELL_ARRAY_ARGUMENT(double, restLength, 0, "ShellForce.addSprings", "numpy.ndarray of float")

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
%typemap(doctype) std::vector<long long> "tuple of int";
%typemap(doctype) std::vector<bool> "tuple of bool";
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

/* The native integrator under the name and with the signature of the package's CustomIntegrator,
   openmm_shell.FrictionLeapfrogIntegrator (dt, friction, feedback, temperature, noise_seed, all with
   its defaults); its former Python name NativeFrictionLeapfrogIntegrator stays an alias (end of file). */
%{
#include <memory>
%}
%ignore OpenMMShell::FrictionLeapfrogIntegrator::FrictionLeapfrogIntegrator(double, double);
%feature("kwargs") OpenMMShell::FrictionLeapfrogIntegrator::FrictionLeapfrogIntegrator;
%typemap(doctype) PyObject* feedback "None";
%extend OpenMMShell::FrictionLeapfrogIntegrator {
    /**
     * Create a FrictionLeapfrogIntegrator.  The arguments are those of openmm_shell.FrictionLeapfrogIntegrator,
     * the package's CustomIntegrator, except that the area feedback belongs to the force here
     * (openmm_shell.native.shell_force(..., feedback=...), ShellForce.setShellFeedback()), so feedback must
     * be None.  NativeFrictionLeapfrogIntegrator is this class under its former name.
     *
     * @param dt           the step size (ps), finite and positive
     * @param friction     the friction coefficient zeta (amu/ps), finite and non-negative
     * @param feedback     None (any other value is refused)
     * @param temperature  kT (kJ/mol: an energy, not Kelvin), finite and non-negative; 0 is athermal
     * @param noise_seed   the seed of the thermal noise (setNoiseSeed())
     */
    FrictionLeapfrogIntegrator(double dt = 0.01, double friction = 6.0, PyObject* feedback = NULL,
                               double temperature = 0.0, long long noise_seed = 0) {
        if (feedback != NULL && feedback != Py_None)
            throw OpenMM::OpenMMException("FrictionLeapfrogIntegrator: feedback must be None: on the native path the "
                                          "feedback is the force's (openmm_shell.native.shell_force(..., feedback=...))");
        std::unique_ptr<OpenMMShell::FrictionLeapfrogIntegrator> integrator(new OpenMMShell::FrictionLeapfrogIntegrator(dt, friction));
        integrator->setTemperature(temperature);
        integrator->setNoiseSeed(noise_seed);
        return integrator.release();
    }
}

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
            throw OpenMM::OpenMMException("FrictionLeapfrogIntegrator.cast: the Integrator is not a FrictionLeapfrogIntegrator");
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

/* The integrator's former Python name, kept for existing scripts and the documentation's references. */
%pythoncode %{
NativeFrictionLeapfrogIntegrator = FrictionLeapfrogIntegrator
%}
