# torchdoor on CPU. The steps are the README's two commands.
FROM python:3.11-slim
WORKDIR /opt/torchdoor
COPY . .
# README command 1 (install part); pybullet ships manylinux wheels, so no compiler is needed.
RUN pip install --no-cache-dir torch==2.13.0 -e ".[dev]"
# README command 2 is `python -m pytest`; the default command runs the main job.
CMD ["python", "-m", "torchdoor.learn"]
