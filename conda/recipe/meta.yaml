# conda-forge recipe for openmm-shell (a sketch: not built or tested by this repository's CI).
#
# What differs from the wheel (.ci/wheel):
# - conda-forge's openmm puts its libraries in $PREFIX/lib and its headers in $PREFIX/include, not in
#   site-packages/OpenMM.libs. CMakeLists.txt finds the SDK from openmm.version.openmm_library_path
#   (= $PREFIX/lib there), so the build works unchanged if conda-forge's package ships the headers the
#   plugin uses (openmm/cpu, openmm/reference, openmm/common, openmm/opencl); the RUNPATH entry
#   $ORIGIN/../../OpenMM.libs/lib is then unused, and conda-build's own RPATH fix-up ($ORIGIN-relative
#   to $PREFIX/lib) finds libOpenMM.so.
# - No build isolation: host openmm and swig come from conda-forge, and openmm must be pinned to the
#   version the plugin is built against ({{ pin_compatible }} below), as pyproject.toml pins it on PyPI.
# - SWIG must be 4.4 or newer (the openmm bindings' runtime version 5); conda-forge's swig 4.x builds
#   where that holds.
# - OpenCL kernels: ocl-icd + khronos-opencl-icd-loader headers in host; CUDA kernels: a separate
#   CUDA variant (cuda-version, cuda-cudart-dev), as conda-forge's openmm-torch does.
{% set name = "openmm-shell" %}
{% set version = "0.1.0" %}

package:
  name: {{ name }}
  version: {{ version }}

source:
  path: ../..

build:
  number: 0
  skip: true  # [not linux]
  script: {{ PYTHON }} -m pip install . --no-deps --no-build-isolation -vv
  entry_points:
    - openmm-shell = openmm_shell.cli:main

requirements:
  build:
    - {{ compiler('cxx') }}
    - {{ stdlib('c') }}
    - cmake >=3.18
    - make
  host:
    - python
    - pip
    - scikit-build-core >=0.10
    - openmm 8.6.1
    - swig >=4.4
    - ocl-icd
    - khronos-opencl-icd-loader
  run:
    - python
    - {{ pin_compatible('openmm', exact=True) }}
    - numpy >=1.24
    - mdtraj >=1.10
    - matplotlib-base >=3.7
    - tqdm >=4.66
    - tomli-w >=1.0
    - dask >=2024.1
    - distributed
    - scipy >=1.10
    - meshio >=5.3
    - pandas >=2.0

test:
  imports:
    - openmm_shell
  commands:
    - python -c "from openmm_shell import native; assert native.AVAILABLE, native.UNAVAILABLE_REASON"
    - openmm-shell run pressure-step --out pressure-step --quiet

about:
  summary: Active elastic shells swollen by hydrostatic pressure (Maji & Rabin network model) in OpenMM
  license: MIT
