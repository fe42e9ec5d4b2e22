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
            - name: GAITPREDICT_LOG_LEVEL
              value: info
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
      volumes:
        - name: cache
          emptyDir:
            sizeLimit: 1Gi
        - name: tmp
          emptyDir:
            medium: Memory
            sizeLimit: 64Mi
