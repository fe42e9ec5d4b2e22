# gaitpredictd Deployment: several replicas, each with its own SQLite cache
# in an emptyDir (results are deterministic, so nothing needs sharing and a
# restarted pod only recomputes). Image: build deploy/container/Containerfile
# and push it; replace the image name below (a placeholder).
#   kubectl apply -k deploy/k8s/
# Checked by tests/deploy/test_deploy_configs.sh (yamllint and a structural
# check in tests/deploy/check_k8s.py; no cluster is available there).
apiVersion: apps/v1
kind: Deployment
metadata:
  name: gaitpredictd
  labels:
    app.kubernetes.io/name: gaitpredictd
    app.kubernetes.io/part-of: gaitpredict
spec:
  replicas: 2
  revisionHistoryLimit: 5
  selector:
    matchLabels:
      app.kubernetes.io/name: gaitpredictd
  strategy:
    type: RollingUpdate
    rollingUpdate:
      maxUnavailable: 0
      maxSurge: 1
  template:
    metadata:
      labels:
        app.kubernetes.io/name: gaitpredictd
        app.kubernetes.io/part-of: gaitpredict
    spec:
      automountServiceAccountToken: false
      enableServiceLinks: false
      terminationGracePeriodSeconds: 30
      securityContext:
        runAsNonRoot: true
        runAsUser: 10001
        runAsGroup: 10001
        fsGroup: 10001
        seccompProfile:
          type: RuntimeDefault
      topologySpreadConstraints:
        - maxSkew: 1
          topologyKey: kubernetes.io/hostname
          whenUnsatisfiable: ScheduleAnyway
          labelSelector:
            matchLabels:
              app.kubernetes.io/name: gaitpredictd
      containers:
        - name: gaitpredictd
          image: registry.example.invalid/gaitpredict/gaitpredictd:0.1.0  # placeholder
          imagePullPolicy: IfNotPresent
          args:
            - --bind
            - 0.0.0.0
            - --port
            - "8080"
            - --db
            - /var/lib/gaitpredict/cache.sqlite
          env:
            # In a pod the daemon must listen on the pod IP; the API has no
            # authentication, so expose it only through the Service and an
            # ingress that terminates TLS. A later release may require an
            # API key for a non-loopback bind: pass it from a Secret here.
            - name: GAITPREDICT_THREADS
              value: "2"
            - name: GAITPREDICT_MAX_BODY_BYTES
              value: "16384"
            - name: GAITPREDICT_MAX_CONNECTIONS
              value: "1024"
            - name: GAITPREDICT_CACHE_MAX_ROWS
              value: "100000"
            # each replica stores a prediction from its second ask on, so
            # one-off inputs cost no disk write (docs/api.md "Cache")
            - name: GAITPREDICT_CACHE_MIN_USES
              value: "2"
            - name: GAITPREDICT_LOG_LEVEL
              value: info
            # The shared stores (docs/security.md "Stores"): patient records,
            # API keys and the audit log, and the jobs queue, on one
            # PostgreSQL database for every replica. The connection strings
            # come from a Secret made outside these manifests (no password
            # here), e.g.
            #   URL='host=pg.example dbname=gaitpredict user=gaitpredict
            #     password=... sslmode=verify-full
            #     sslrootcert=/etc/gaitpredict/pg/ca.crt'   (one line)
            #   kubectl create secret generic gaitpredict-db \
            #     --from-literal=records-url="$URL" --from-literal=jobs-url="$URL" \
            #     --from-file=ca.crt=<the server's CA certificate>
            # Without the Secret each pod keeps its own SQLite records and
            # jobs in its emptyDir: fit for one replica only, and lost with it.
            - name: GAITPREDICT_RECORDS_DB
              valueFrom:
                secretKeyRef:
                  name: gaitpredict-db
                  key: records-url
                  optional: true
            - name: GAITPREDICT_JOBS_DB
              valueFrom:
                secretKeyRef:
                  name: gaitpredict-db
                  key: jobs-url
                  optional: true
          ports:
            - name: http
              containerPort: 8080
              protocol: TCP
          startupProbe:
            httpGet:
              path: /v1/health
              port: http
            periodSeconds: 1
            failureThreshold: 30
          livenessProbe:
            httpGet:
              path: /v1/health
              port: http
            periodSeconds: 10
            timeoutSeconds: 2
            failureThreshold: 3
          readinessProbe:
            httpGet:
              path: /v1/health
              port: http
            periodSeconds: 5
            timeoutSeconds: 2
            failureThreshold: 2
          resources:
            requests:
              cpu: 250m
              memory: 64Mi
            limits:
              cpu: "2"
              memory: 512Mi
          securityContext:
            allowPrivilegeEscalation: false
            readOnlyRootFilesystem: true
            runAsNonRoot: true
            runAsUser: 10001
            runAsGroup: 10001
            privileged: false
            capabilities:
              drop:
                - ALL
          volumeMounts:
            # The SQLite cache and its -wal/-shm files.
            - name: cache
              mountPath: /var/lib/gaitpredict
            # SQLite's temporary files, with the root file system read-only.
            - name: tmp
              mountPath: /tmp
            # The PostgreSQL server's CA (sslrootcert in the connection string).
            - name: pg-ca
              mountPath: /etc/gaitpredict/pg
              readOnly: true
      volumes:
        - name: cache
          emptyDir:
            sizeLimit: 1Gi
        - name: tmp
          emptyDir:
            medium: Memory
            sizeLimit: 64Mi
        - name: pg-ca
          secret:
            secretName: gaitpredict-db
            optional: true
            items:
              - key: ca.crt
                path: ca.crt
