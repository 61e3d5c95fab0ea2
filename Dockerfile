# leafshell on Debian's FEniCSx packages (not the PyPI wheel).
#   docker build -t leafshell .                      (Debian stable: dolfinx 0.9)
#   docker build --build-arg DEBIAN=sid -t leafshell .   (Debian sid: dolfinx 0.11)
#   docker run leafshell              -> the demo (results in /opt/leafshell/results)
#   docker run leafshell make test    -> the test suite
# The recipe is checked without a Docker engine by scripts/check-image-recipe.
ARG DEBIAN=trixie
FROM debian:${DEBIAN}

RUN apt-get update && DEBIAN_FRONTEND=noninteractive apt-get install -y --no-install-recommends \
        python3-dolfinx-real python3-petsc4py-real python3-slepc4py-real python3-gmsh \
        python3-mpi4py python3-h5py python3-matplotlib python3-numpy python3-pytest python3-pyvista \
        python3-setuptools python3-pip openmpi-bin xvfb xauth tini make git ca-certificates \
    && rm -rf /var/lib/apt/lists/*

WORKDIR /opt/leafshell
COPY . /opt/leafshell
RUN python3 -m pip install --no-deps --no-build-isolation --break-system-packages -e /opt/leafshell

# Use Debian's python3 (no venv); Open MPI needs these to run as root in a container.
ENV LEAFSHELL_PYTHON=python3 \
    OMPI_ALLOW_RUN_AS_ROOT=1 \
    OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 \
    OMPI_MCA_rmaps_base_oversubscribe=1

# Debian's VTK renders off screen only with an X server: run everything under xvfb-run, itself
# under tini: xvfb-run as PID 1 never sees Xvfb's ready signal and hangs.
ENTRYPOINT ["tini", "--", "xvfb-run", "-a"]
CMD ["make", "demo"]
