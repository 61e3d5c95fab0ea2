# leafshell on Debian's FEniCSx packages (not the PyPI wheel).
#   docker build -t leafshell .                          (trixie: dolfinx 0.9.0, PETSc 3.22.5)
#   docker build --build-arg DEBIAN=sid -t leafshell .   (Debian unstable; not checked)
#   docker run leafshell              -> the demo (results in /opt/leafshell/results/leaf)
#   docker run leafshell make test    -> the test suite
# scripts/check-image builds this with podman and runs both commands (its last result:
# docs/reliability.md); scripts/check-image-recipe replays the steps in a chroot instead.
# On a shared 2-core machine: a build from the bare base image 2 min 23 s, image 3.91 GB, the
# demo 2 min 36 s (solve 120.7 s on 2 ranks); `scripts/check-image --beside`: the leaf to
# eps0 = 0.02 serially solves in 1.01 (and 0.90) times the PyPI wheel's time (OpenBLAS;
# docs/performance.md).
ARG DEBIAN=trixie
FROM debian:${DEBIAN}

RUN apt-get update && DEBIAN_FRONTEND=noninteractive apt-get install -y --no-install-recommends \
        python3-dolfinx-real python3-petsc4py-real python3-slepc4py-real python3-gmsh \
        python3-mpi4py python3-h5py python3-matplotlib python3-numpy python3-pytest python3-pyvista \
        python3-setuptools python3-pip openmpi-bin xvfb xauth tini make git ca-certificates \
        libopenblas0-serial \
    && rm -rf /var/lib/apt/lists/*

# MUMPS's dense kernels on OpenBLAS, not on the reference BLAS/LAPACK (libblas3, liblapack3)
# that Debian's packages pull in: select OpenBLAS's libblas.so.3 and liblapack.so.3 for this
# architecture. The serial build: one thread per MPI rank, so ranks never oversubscribe cores.
RUN for lib in libblas.so.3 liblapack.so.3; do \
        name=$(update-alternatives --get-selections | awk -v l="$lib" 'index($1, l "-") == 1 { print $1 }') \
        && update-alternatives --set "$name" "$(update-alternatives --list "$name" | grep /openblas-serial/)" \
        || exit 1; \
    done

WORKDIR /opt/leafshell
COPY . /opt/leafshell
RUN python3 -m pip install --no-deps --no-build-isolation --break-system-packages -e /opt/leafshell

# Use Debian's python3 (no venv); one BLAS/OpenMP thread per rank (as the PyPI wheel's
# single-threaded OpenBLAS); Open MPI needs the rest to run as root in a container.
ENV LEAFSHELL_PYTHON=python3 \
    OPENBLAS_NUM_THREADS=1 \
    OMP_NUM_THREADS=1 \
    OMPI_ALLOW_RUN_AS_ROOT=1 \
    OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 \
    OMPI_MCA_rmaps_base_oversubscribe=1

# Debian's VTK renders off screen only with an X server: run everything under xvfb-run, itself
# under tini: xvfb-run as PID 1 never sees Xvfb's ready signal and hangs.
ENTRYPOINT ["tini", "--", "xvfb-run", "-a"]
CMD ["make", "demo"]
