# torchdoor on CPU: the runtime (no dev extra), the main job as the default command.
#   docker build -t torchdoor .
#   mkdir -p runs    # yours: a folder Docker creates for -v is root's, which the image's user cannot write
#   docker run --rm --user "$(id -u):$(id -g)" -v "$PWD/runs:/home/torchdoor/runs" torchdoor  # main job
#   docker run --rm torchdoor python -m torchdoor.learn --task drawer --seed 3
FROM python:3.11-slim

ENV PIP_NO_CACHE_DIR=1 PIP_DISABLE_PIP_VERSION_CHECK=1 PYTHONUNBUFFERED=1
# CPU-only torch from PyTorch's CPU wheel index (pip would otherwise pick the CUDA build)
RUN pip install torch==2.13.0 --index-url https://download.pytorch.org/whl/cpu

WORKDIR /opt/torchdoor
# the dependency layer: only pyproject.toml and an empty package (version, no code, an empty
# README), so editing code or the README keeps it cached
COPY pyproject.toml ./
RUN mkdir -p torchdoor/sim urdf configs/tasks/variants && touch README.md \
    && echo '__version__ = "0"' > torchdoor/__init__.py \
    && pip install . && pip uninstall -y torchdoor && rm -rf torchdoor urdf configs build README.md
# the code and its data (urdf/, configs/ ship inside the package), without reinstalling deps
COPY README.md ./
COPY torchdoor ./torchdoor
COPY urdf ./urdf
COPY configs ./configs
RUN pip install --no-deps . && rm -rf build

RUN useradd --create-home torchdoor
USER torchdoor
WORKDIR /home/torchdoor
VOLUME ["/home/torchdoor/runs"]
CMD ["python", "-m", "torchdoor.learn"]
