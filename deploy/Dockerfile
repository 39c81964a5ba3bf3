# vorexd in a container, built with the project's own install script on Debian 12.
#   docker build -f deploy/Dockerfile -t vorexd .
#   docker run --rm -p 7411:7411 -v vorex-data:/var/lib/vorex vorexd --token SECRET
# Without --token only loopback clients are admitted, which from outside the container means
# nobody: pass a fleet token. DDS needs --network host (discovery is multicast/UDP).
FROM debian:12 AS build
WORKDIR /src
COPY deploy/install-deps.sh deploy/install-deps.sh
RUN bash deploy/install-deps.sh
COPY . .
RUN cmake --preset release >/dev/null && cmake --build --preset release --target vorexd vorex

FROM debian:12
COPY deploy/install-deps.sh /tmp/install-deps.sh
# The runtime needs the same libraries; the script is the one list of them.
RUN bash /tmp/install-deps.sh && rm -rf /var/lib/apt/lists/* \
 && useradd --system --home /var/lib/vorex --create-home vorex
COPY --from=build /src/build/release/server/vorexd /usr/local/bin/vorexd
COPY --from=build /src/build/release/cli/vorex /usr/local/bin/vorex
COPY deploy/vorexd.yaml /etc/vorex/vorexd.yaml
COPY deploy/cyclonedds-loopback.xml /etc/vorex/cyclonedds.xml
COPY policies /usr/local/share/vorex/policies
ENV VOREX_POLICY_DIR=/usr/local/share/vorex/policies
USER vorex
WORKDIR /var/lib/vorex
EXPOSE 7411
ENTRYPOINT ["/usr/local/bin/vorexd", "--config", "/etc/vorex/vorexd.yaml", "--listen", "0.0.0.0:7411", "--db", "/var/lib/vorex/vorex.db"]
